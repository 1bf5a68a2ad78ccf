#pragma once
// How far a sweep calibration is from the simulator's truth, for `etex calibrate --json` and
// scripts/bench-calibration on a simulated capture. The truth: ground_truth/camera_truth.json
// (the lens and cam_from_world of every frame, so cam_from_table = cam_from_world *
// world_from_table(angle)) and the recorded rig-config's sim.lasers (each plane in the table
// frame) and sim.lights (each position in the table frame). Only evaluation reads these; the calibration itself never does.
#include <nlohmann/json.hpp>

#include "common/camera_model.h"
#include "common/dataset.h"
#include "host/calibrate/calibrate_sweep.h"

namespace er {

struct LensError {
  double median_px = 0, p95_px = 0;
  Mat3 est_from_true = Mat3::Identity();  // the camera rotation the comparison allowed
};

// Over a (cols + 1) x (rows + 1) grid of the whole image: each grid pixel's true ray through the
// estimate, after the camera rotation that best maps the true rays onto the estimate's (cx, cy
// trade against a small turn of the camera, which no image can tell apart).
LensError CompareLenses(const Intrinsics& truth, const Intrinsics& est, int cols = 32, int rows = 24);

// The rig's figures are taken in the estimate's camera frame: the truth turned by the lens
// comparison's rotation (a principal point 0.4 px off is a 0.03 deg turn of the whole camera
// frame, 0.3 mm across the line of sight at the table; every pixel stays where it was). The
// figures without that turn are given too (*_raw).
// Null when the capture holds no simulator truth; otherwise
// {intrinsics: {fx_rel, fy_rel, cx_px, cy_px, lens_median_px, lens_p95_px}, axis: {direction_deg,
//  position_mm, position_along_sight_mm, origin_height_mm, direction_raw_deg, position_raw_mm},
//  lasers: {line: {normal_deg, offset_mm, normal_raw_deg}},
//  lights: {id: {position_mm, delta_mm [x, y, z], fitted}}} (fitted false: the typed-in position).
// position_mm is the distance between the calibration's light and the true one.
nlohmann::json CompareWithTruth(const Dataset& d, const SweepCalibration& c);

}  // namespace er
