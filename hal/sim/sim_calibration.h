#pragma once
// The simulated rig's truth: the camera pose and lens the simulator renders with. A rig's
// calibration is off its truth, so sim.json gives them apart from its calibration section, and
// what the host recovers can be told from what it was given.
#include "common/geometry.h"
#include "common/rig_config.h"

namespace er::hal::sim {

// sim.true_cam_from_table when given, otherwise the calibration's.
const Pose3& TrueCamFromTable(const RigConfig& config);
// The lens the simulated camera renders through: sim.true_camera when given, otherwise the
// calibration's.
const Intrinsics& TrueCamera(const RigConfig& config);

}  // namespace er::hal::sim
