#pragma once
// How far a fitted photometry is from the simulator's ($.sim.photometry of the recorded
// rig-config, its vignetting centred on the true principal point), for `etex calibrate --json`.
#include <nlohmann/json.hpp>

#include "common/camera_model.h"
#include "common/photometry.h"

namespace er {

// Null when the rig-config has no $.sim. Otherwise, over a 33 x 25 grid of the image and the
// three channels, the fitted flat field (vignetting x white balance) against the true one:
// {flat_field_max_rel, flat_field_p95_rel, white_balance_rel [r, g, b], vignetting_centre_px
// [dx, dy], response_max_rel (g(f(x)) / x - 1 over linear x in [0.01, 1]), response_max_abs}.
nlohmann::json ComparePhotometry(const nlohmann::json& rig_config, const Intrinsics& true_camera, const Photometry& fit);

}  // namespace er
