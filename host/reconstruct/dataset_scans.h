#pragma once
// The grid kind of range pass on a dataset folder (range_pass.h): reads the range pass
// (organised range scans from a rig or `etex import stanford-range`, point clouds / meshes from
// `etex import ply|obj`), takes the table angles from the tags and the table axis from the
// calibration (or the import record).
//
// World frame of the products (registration.json "world"):
//   "table"      the dataset has a calibration with scanner_from_table (a rig): the mesh and
//                world_from_scan are in the rig's world, the table frame at angle 0, so later
//                stages use cam_from_world = cam_from_table * TableFromWorld(angle) directly.
//                world_from_scan_0 = (scanner_from_table * TableFromWorld(angle_0))^-1.
//   "first_scan" otherwise (imports): the first scan's frame, world_from_scan_0 = identity.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset.h"
#include "common/geometry.h"
#include "host/reconstruct/reconstruct.h"

namespace er {

struct DatasetScans {
  std::vector<std::string> files;     // relative to the dataset, e.g. "range/000001.ply"
  // Measured table angle of each scan (tags); NaN for a scan imported without one.
  std::vector<double> angles_deg;
  std::vector<ScanCloud> clouds;
  double seconds = 0.0;               // reading and the per-scan step
  // The rig world from the first scan's frame, when the calibration gives scanner_from_table.
  std::optional<Pose3> world_from_first;
  std::string axis_source;            // "calibration" | "import" | "estimated"
};

// Reads the range frames and fits `options` to the dataset: the scanner model
// (options.scan.perspective / view_direction) and the registration's axis, axis point and
// priors. Throws er::Error naming the file of a frame that cannot be read.
DatasetScans LoadDatasetScans(const Dataset& dataset, ReconstructOptions& options);

// Moves poses, axis and mesh into the dataset's world frame (see above).
void ToDatasetWorld(const DatasetScans& scans, ReconstructResult& result);

// registration.json: RegistrationJson plus "world" ("table" | "first_scan") and a note.
nlohmann::json DatasetRegistrationJson(const DatasetScans& scans, const ReconstructResult& result);

}  // namespace er
