#pragma once
// A detected board's pose through known intrinsics (cv::solvePnP on the corners' undistorted,
// normalised rays): for frames that image the board again after the intrinsics were fitted
// from other views (the calibration pass's frames under a further light).
#include "common/board_spec.h"
#include "common/camera_model.h"
#include "common/geometry.h"
#include "host/calibrate/board_detect.h"

namespace er {

// False when the detection is unusable or the solver fails.
bool BoardPoseFromDetection(const BoardDetection& d, const BoardSpec& b, const Intrinsics& k, Pose3& cam_from_board);

}  // namespace er
