#include "hal/sim/sim_calibration.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

namespace er::hal::sim {
namespace {

// A uniformly distributed unit vector.
Vec3 RandomDirection(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (;;) {
    const Vec3 v(g(rng), g(rng), g(rng));
    if (v.norm() > 1e-6) return v.normalized();
  }
}

}  // namespace

Pose3 TrueCamFromTable(const RigConfig& config) {
  if (config.sim.true_cam_from_table) return *config.sim.true_cam_from_table;
  const SimConfig::CalibrationError& e = config.sim.calibration_error;
  const Pose3& recorded = config.calibration.cam_from_table;
  std::mt19937_64 rng(e.seed);
  const Vec3 axis = RandomDirection(rng);
  const Vec3 dir = RandomDirection(rng);
  // Distance from the camera to the table's origin (what the camera looks at).
  const double distance = recorded.translation().norm();
  Pose3 error = Pose3::Identity();
  error.linear() = Eigen::AngleAxisd(e.rotation_deg * M_PI / 180.0, axis).toRotationMatrix();
  error.translation() = e.translation_frac * distance * dir;
  return error * recorded;
}

const Intrinsics& TrueCamera(const RigConfig& config) {
  return config.sim.true_camera ? *config.sim.true_camera : config.calibration.camera;
}

}  // namespace er::hal::sim
