#pragma once
// A small simulated capture for the cell tests, straight from hal/sim: the rig-config's scene
// (the default cat, its true mesh) rendered at 160x120 at a few table angles with the true poses,
// so every test has ground truth. Built once per test binary (the mesh takes a second).
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/clock.h"
#include "common/rig_config.h"
#include "tests/support/small_sim_json.h"
#include "hal/sim/scene.h"
#include "hal/sim/sim_calibration.h"
#include "host/cells/cell_frames.h"

namespace er::test {

class TempFolder {
 public:
  TempFolder() {
    std::string t = (std::filesystem::temp_directory_path() / "er-cells-XXXXXX").string();
    path_ = ::mkdtemp(t.data());
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct SimCapture {
  RigConfig config;
  std::shared_ptr<const hal::sim::Scene> scene;
  std::vector<CellFrame> frames;
  std::vector<RgbImage> images;
};

inline hal::sim::RenderRequest RequestAt(const RigConfig& config, double angle_deg) {
  hal::sim::RenderRequest req;
  req.table_from_world = TableFromWorld(angle_deg);
  req.cam_from_world = config.calibration.cam_from_table * req.table_from_world;
  req.intrinsics = hal::sim::TrueCamera(config);
  req.lights_on = {0};
  req.noise_sigma = config.sim.camera_noise_sigma;
  req.noise_seed = static_cast<std::uint64_t>(angle_deg * 1000) + 7;
  req.supersample = config.sim.supersample;
  return req;
}

// `count` frames `step_deg` apart at 160x120.
inline const SimCapture& SmallSimCapture(int count = 8, double step_deg = 45.0) {
  static std::unique_ptr<SimCapture> cached;
  static int cached_count = 0;
  if (cached && cached_count == count) return *cached;
  auto c = std::make_unique<SimCapture>();
  nlohmann::json j = test::SmallSimRigJson();
  Status s = ParseRigConfig(j, c->config, "cells-test");
  EXPECT_TRUE(s.ok()) << s.ToString();
  s = hal::sim::MakeScene(c->config, c->scene);
  EXPECT_TRUE(s.ok()) << s.ToString();
  for (int i = 0; i < count; ++i) {
    const double angle = i * step_deg;
    const hal::sim::RenderRequest req = RequestAt(c->config, angle);
    CellFrame f;
    f.seq = static_cast<std::uint64_t>(i + 1);
    f.light_id = 0;
    f.table_angle_deg = angle;
    f.cam_from_world = req.cam_from_world;
    f.intrinsics = req.intrinsics;
    RgbImage img;
    img.width = req.intrinsics.width;
    img.height = req.intrinsics.height;
    img.data = c->scene->RenderColour(req);
    c->frames.push_back(f);
    c->images.push_back(std::move(img));
  }
  cached = std::move(c);
  cached_count = count;
  return *cached;
}

}  // namespace er::test
