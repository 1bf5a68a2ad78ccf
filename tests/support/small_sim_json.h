#pragma once
// rig-config/sim.json as JSON with a 160x120 colour camera (the same lens, distortion and all,
// scaled to match): the small simulated rig the sequencer, cell and line-laser tests start from.
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/geometry.h"

namespace er::test {

// Scales every camera intrinsics object of a rig-config JSON (the calibration's and the
// simulator's true lens) to width x height, keeping the lens's distortion.
inline void ScaleCameraJson(nlohmann::json& j, int width, int height) {
  j["camera"]["width"] = width;
  j["camera"]["height"] = height;
  auto scale = [&](nlohmann::json& k) {
    Intrinsics in;
    const Status s = IntrinsicsFromJson(k, in, "$.intrinsics");
    EXPECT_TRUE(s.ok()) << s.ToString();
    k = IntrinsicsToJson(in.Scaled(width, height));
  };
  scale(j["calibration"]["camera"]["intrinsics"]);
  if (j.contains("sim") && j["sim"].contains("true_camera")) scale(j["sim"]["true_camera"]);
}

inline nlohmann::json SmallSimRigJson() {
  nlohmann::json j;
  std::ifstream in(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json");
  in >> j;
  ScaleCameraJson(j, 160, 120);
  return j;
}

}  // namespace er::test
