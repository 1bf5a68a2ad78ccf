#pragma once
// How far poses are from a capture's ground truth, as RMS reprojection error of the model's
// vertices (pixels): what `etex align` prints when the capture has ground truth.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset.h"
#include "common/poses.h"

namespace er {

struct TruthError {
  bool available = false;      // the capture has ground_truth/poses.json (and every frame in it)
  std::vector<double> before;  // per frame: the initial pose (calibration * tagged angle)
  std::vector<double> after;   // per frame: the aligned pose
  nlohmann::json ToJson() const;  // mean / median / max of both
};

// `aligned` as written by AlignDataset (extra.alignment.frames[].initial_cam_from_world);
// `vertices` the points to project (the ground-truth mesh, or the model's).
TruthError ErrorAgainstTruth(const Dataset& ds, const PosesFile& aligned, const std::vector<Eigen::Vector3f>& vertices);

}  // namespace er
