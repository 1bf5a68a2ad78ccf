#pragma once
// The simulated rig's true camera pose: the recorded calibration is deliberately off by
// sim.calibration_error (as a real rig's calibration is off its truth), so that what the host
// recovers from the images can be told apart from what it was given.
#include "common/geometry.h"
#include "common/rig_config.h"

namespace er::hal::sim {

// sim.true_cam_from_table when given; otherwise error * calibration.cam_from_table, the error a
// rotation of rotation_deg about a seeded random axis through the camera centre and a
// translation of translation_frac * |camera-to-table distance| in a seeded random direction.
Pose3 TrueCamFromTable(const RigConfig& config);
// The lens the simulated camera renders through: sim.true_camera when given, otherwise the
// calibration's.
const Intrinsics& TrueCamera(const RigConfig& config);

}  // namespace er::hal::sim
