#include "hal/sim/sim_calibration.h"

namespace er::hal::sim {

const Pose3& TrueCamFromTable(const RigConfig& config) {
  return config.sim.true_cam_from_table ? *config.sim.true_cam_from_table : config.calibration.cam_from_table;
}

const Intrinsics& TrueCamera(const RigConfig& config) {
  return config.sim.true_camera ? *config.sim.true_camera : config.calibration.camera;
}

}  // namespace er::hal::sim
