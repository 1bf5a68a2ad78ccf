#pragma once
// How far a sweep calibration is from the simulator's truth, for `etex calibrate --json` and
// scripts/bench-calibration on a simulated capture. The truth: ground_truth/camera_truth.json
// (the lens and cam_from_world of every frame, so cam_from_table = cam_from_world *
// world_from_table(angle)) and the recorded rig-config's sim.lasers (each plane in the table
// frame). Only evaluation reads these; the calibration itself never does.
#include <nlohmann/json.hpp>

#include "common/camera_model.h"
#include "common/dataset.h"
#include "host/calibrate/calibrate_sweep.h"

namespace er {

struct LensError {
  double median_px = 0, p95_px = 0;
};

// Over a (cols + 1) x (rows + 1) grid of the whole image: each grid pixel's true ray through the
// estimate, after the camera rotation that best maps the true rays onto the estimate's (cx, cy
// trade against a small turn of the camera, which no image can tell apart).
LensError CompareLenses(const Intrinsics& truth, const Intrinsics& est, int cols = 32, int rows = 24);

// Null when the capture holds no simulator truth; otherwise
// {intrinsics: {fx_rel, fy_rel, cx_px, cy_px, lens_median_px, lens_p95_px}, axis: {direction_deg,
//  position_mm, position_along_sight_mm, origin_height_mm}, lasers: {line: {normal_deg, offset_mm}}}.
nlohmann::json CompareWithTruth(const Dataset& d, const SweepCalibration& c);

}  // namespace er
