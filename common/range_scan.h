#pragma once
// An organised range image: rows x cols grid cells, each with at most one point, in the
// scanner's frame (metres), with the laser's reflectance (0..1) per point.
//
// Two scanners fill it:
//  - a range finder ("sim"): its own rows x cols ray grid (calibration.scanner);
//  - a line laser ("line-laser"): one laser's profile at one stop, rows = the camera image's
//    rows (vertical stripe; its columns for a horizontal one) x cols = range_scanner.peaks_per_line.
//    Entry (r, i) is the stripe's i-th sub-pixel peak on image row r, left to right (the brightest
//    ones, common/stripe_peak.h), triangulated on that laser's calibrated plane, in the
//    scanner frame (calibration.scanner_from_table; a line-laser rig sets it equal to
//    cam_from_table, so it is the camera frame); reflectance = the peak's laser-on minus
//    laser-off difference / 255. The peak's image column is the point's projection through
//    calibration.camera (the point lies on that pixel's ray). The frame's tag names the laser
//    (FrameTag::laser) and the stop (step_index, angles).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"

namespace er {

struct RangeScan {
  int rows = 0;
  int cols = 0;
  std::vector<Eigen::Vector3f> points;  // rows * cols, row-major; undefined where !valid
  std::vector<float> reflectance;       // rows * cols
  std::vector<std::uint8_t> valid;      // rows * cols, 1 where the cell has a point

  void Resize(int r, int c);
  std::size_t Index(int r, int c) const { return static_cast<std::size_t>(r) * cols + c; }
  std::size_t ValidCount() const;
};

// The Stanford range-image PLY layout: "obj_info num_cols C", "obj_info num_rows R",
// element vertex (x y z intensity), element range_grid (rows*cols lists of 0 or 1 vertex index).
// We write binary little-endian; the reader takes ASCII (as in Stanford's files) and binary,
// with or without intensity.
// Rows are kept in the file's order: row r is the r-th run of `cols` range_grid entries. In
// Stanford's Cyberware files that puts the bottom of the object first (row 0 has the smallest y,
// y up; columns run along +x), so such a grid is upside down as an image. A file without an
// intensity property (Stanford's) reads with reflectance 0 everywhere. A grid cell listing more
// than one vertex, or a vertex index out of range, is an error; vertices no cell uses are dropped.
std::vector<std::uint8_t> RangeScanPlyBytes(const RangeScan& scan);
Status ParseRangeScanPly(std::span<const std::uint8_t> bytes, const std::string& name,
                         RangeScan& out);
Status ReadRangeScanPly(const std::string& path, RangeScan& out);

}  // namespace er
