#pragma once
// `etex import stanford-range|ply|obj FILES... --out DATASET`: outside scans as a dataset with
// one range pass (range_dataset.h). Every file is read and checked before anything is written,
// so a bad file leaves no half-written dataset.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"

namespace er {

struct ScanImportOptions {
  // The files, in table order (the first one's frame is the reconstruction's world).
  std::vector<std::string> files;
  // Table angle of each file (degrees, the rig's sense: the object turns counter-clockwise
  // about the axis); empty, or an entry without a value, = unknown: reconstruct registers
  // those files globally, with no prior.
  std::vector<std::optional<double>> angles_deg;
  // The table's rotation axis in the files' frame (direction of table +z); unset = unknown.
  std::optional<Eigen::Vector3d> axis;
  // stanford-range: direction from the object toward the (parallel-ray) scanner. Stanford's
  // Cyberware scans look from +z.
  Eigen::Vector3d view_direction{0.0, 0.0, 1.0};
  // The dataset folder to create.
  std::string out;

  Status Check() const;
};

// Stanford range PLY files (obj_info num_cols/num_rows + range_grid, common/range_scan.h).
// Throws er::Error naming the file (and line or element) of a bad one.
void ImportStanfordRange(const ScanImportOptions& options);

// Plain PLY or OBJ point clouds and meshes (format "ply" | "obj"); stored as mesh PLYs.
void ImportPointClouds(const ScanImportOptions& options, const std::string& format);

// "1,2.5,-3" -> numbers; throws er::Error naming `what` on a bad list.
std::vector<double> ParseNumberList(const std::string& text, const std::string& what);
// The same with "?" for an unknown entry: "0,45,?,180".
std::vector<std::optional<double>> ParseAngleList(const std::string& text, const std::string& what);

}  // namespace er
