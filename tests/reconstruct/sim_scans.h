#pragma once
// Range scans of the simulated rig's scene (hal/sim: the default object, its true mesh in the
// world frame), taken as the sim scanner takes them: scanner_from_world = scanner_from_table *
// TableFromWorld(angle) through the calibrated grid. The nominal calibration is used for both
// the scans and the dataset, so the truth and our world frame agree exactly. Built once per
// test binary.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "common/rig_config.h"
#include "hal/sim/scene.h"
#include "tests/support/small_sim_json.h"

namespace er::test {

struct SimRig {
  RigConfig config;
  std::shared_ptr<const hal::sim::Scene> scene;
  Intrinsics grid;  // the scanner's sampling grid
  Status status;    // why the scene is missing (built without Embree)
};

inline const SimRig& GetSimRig(int cols = 320, int rows = 240) {
  static std::unique_ptr<SimRig> cached;
  if (cached) return *cached;
  auto rig = std::make_unique<SimRig>();
  const nlohmann::json j = test::SimRigJson();
  rig->status = ParseRigConfig(j, rig->config, "reconstruct-test");
  if (rig->status.ok()) rig->status = hal::sim::MakeScene(rig->config, rig->scene);
  rig->grid = rig->config.calibration.scanner.Scaled(cols, rows);
  cached = std::move(rig);
  return *cached;
}

inline Pose3 SimScannerFromWorld(const SimRig& rig, double angle_deg) {
  return rig.config.calibration.scanner_from_table * TableFromWorld(angle_deg);
}

inline RangeScan SimScanAt(const SimRig& rig, double angle_deg, std::uint64_t seed) {
  return rig.scene->ScanRange(SimScannerFromWorld(rig, angle_deg), rig.grid,
                              rig.config.sim.range_noise_m, seed);
}

class TempDir {
 public:
  TempDir() {
    std::string t = (std::filesystem::temp_directory_path() / "er-recon-XXXXXX").string();
    path_ = ::mkdtemp(t.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace er::test
