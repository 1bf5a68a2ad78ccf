#pragma once
// One range scan as an oriented point cloud: points with normals taken from the organised grid
// (a normal never mixes points across a depth jump), with outliers and grazing-angle points
// removed. Everything stays in the scan's own frame.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/mesh.h"
#include "common/range_scan.h"
#include "common/status.h"

namespace er {

struct ScanCloudOptions {
  // Half size of the grid window a normal is fitted over (2 = 5 x 5 cells).
  int normal_window = 2;
  // A grid neighbour (dr, dc) joins the fit only if it lies within this many grid spacings of the
  // centre point (spacing measured per scan along rows and columns, scaled by |dr|, |dc|).
  double max_gap_factor = 3.0;
  // A point needs at least this many accepted neighbours for a normal; others are dropped.
  int min_neighbours = 6;
  // Points within this many grid cells of the scan's edge (an empty cell or a depth jump) are
  // dropped: range scanners return their worst samples there (mixed pixels). 0 = keep them.
  int edge_margin = 2;
  // Points whose normal is farther than this from the viewing ray are dropped (degrees).
  double max_grazing_deg = 75.0;
  // true: the scanner sits at the scan frame's origin (a camera-like scanner, z forward), so the
  // ray to the scanner is -p. false: a parallel-ray scanner looking from view_direction.
  bool perspective = false;
  // Direction from the object toward the scanner in the scan frame when !perspective. Stanford's
  // Cyberware scans look from +z.
  Eigen::Vector3d view_direction{0.0, 0.0, 1.0};
  // Statistical outlier removal: neighbours per point and the std-dev ratio (0 neighbours = off).
  int outlier_neighbours = 20;
  double outlier_std_ratio = 2.0;

  Status Check() const;
};

struct ScanCloud {
  std::vector<Eigen::Vector3d> points;   // scan frame, metres
  std::vector<Eigen::Vector3d> normals;  // unit, toward the scanner
  std::vector<float> reflectance;        // one per point, 0..1
  bool has_reflectance = false;          // false when the scan carried none (all zero)
  double row_spacing = 0.0;              // median distance between row neighbours (metres)
  double col_spacing = 0.0;              // the same between column neighbours
  // What was dropped, for reports.
  std::size_t grid_points = 0;
  std::size_t dropped_no_normal = 0;
  std::size_t dropped_edge = 0;
  std::size_t dropped_grazing = 0;
  std::size_t dropped_outliers = 0;

  Eigen::Vector3d Centroid() const;
};

// Grid normals only (no filtering by angle or outliers): per cell of the grid, a unit normal
// toward the scanner, or zero where no normal could be fitted. Exposed for tests.
std::vector<Eigen::Vector3d> GridNormals(const RangeScan& scan, const ScanCloudOptions& options,
                                         double* row_spacing = nullptr,
                                         double* col_spacing = nullptr);

// 1 for grid cells within edge_margin cells of the scan's edge (see ScanCloudOptions), given
// the row and column spacings GridNormals measured.
std::vector<std::uint8_t> GridEdgeMask(const RangeScan& scan, const ScanCloudOptions& options,
                                       double row_spacing, double col_spacing);

// The whole per-scan step. Throws er::Error on bad options or an empty scan.
ScanCloud MakeScanCloud(const RangeScan& scan, const ScanCloudOptions& options);

// The same for an unorganised scan (an imported point cloud or mesh): normals from the faces,
// else the file's, else estimated from the 20 nearest neighbours and oriented outward; no
// grazing or edge filter (no viewpoint is known); outlier removal as above.
ScanCloud MakeScanCloudFromMesh(const TriMesh& mesh, const ScanCloudOptions& options);

}  // namespace er
