#pragma once
// rig-config/sim.json as the tests of the stages after calibration start from it (SimRigJson),
// and at 160x120 (the same lens, distortion and all, scaled to match): the small simulated rig
// the sequencer, cell and line-laser tests start from.
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "common/rig_config.h"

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

// sim.json's calibration is what a person types in before calibrating (a nominal lens without
// distortion); etex calibrate's tests start there. The tests of the later stages start from a
// calibrated lens: the calibration's lens is the one the simulator renders through (a test that
// changes it changes both). cam_from_table stays the typed-in one, 2 degrees off the truth,
// which the alignment recovers.
inline void CalibrateLensJson(nlohmann::json& j) {
  j["calibration"]["camera"]["intrinsics"] = j["sim"]["true_camera"];
  j["sim"].erase("true_camera");
}

// The paper's laser range finder in place of sim.json's line lasers: the simulator's dense range
// scanner (320x240 grids, f 420 px) at its true pose, calibrated; it sees a whole view a stop, so
// every range pass takes 12 stops of 30 degrees.
inline void DenseRangeScannerJson(nlohmann::json& j) {
  for (auto& [name, profile] : j["profiles"].items())
    for (nlohmann::json& pass : profile["passes"])
      if (pass["pass"] == "range") {
        pass["count"] = 12;
        pass["step_deg"] = 30.0;
      }
  const int cols = j["range_scanner"]["cols"], rows = j["range_scanner"]["rows"];
  j["range_scanner"]["backend"] = "sim";
  const Intrinsics dense = Intrinsics{320, 240, 420.0, 420.0, 160.0, 120.0}.Scaled(cols, rows);
  j["calibration"]["scanner"]["intrinsics"] = IntrinsicsToJson(dense);
  j["calibration"]["scanner"]["scanner_from_table"] = j["sim"]["true_scanner_from_table"];
}

// The tests of the later stages also start from a camera with neither response, colour cast
// nor vignetting to calibrate (the identity photometry is then exact), and a person who props
// the board at every request: the photometry's own tests start from sim.json's.
inline void NeutralCameraJson(nlohmann::json& j) {
  j["sim"].erase("photometry");
  j["sim"].erase("person");
}

// rig-config/sim.json with a calibrated lens, a neutral camera and the dense range scanner.
inline nlohmann::json SimRigJson() {
  nlohmann::json j;
  std::ifstream in(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json");
  in >> j;
  CalibrateLensJson(j);
  NeutralCameraJson(j);
  DenseRangeScannerJson(j);
  return j;
}

// SimRigJson parsed, as loaded from sim.json's folder.
inline RigConfig SimRigConfig() {
  RigConfig c;
  const Status s = ParseRigConfig(SimRigJson(), c, std::string(ER_SOURCE_DIR) + "/rig-config/sim.json");
  EXPECT_TRUE(s.ok()) << s.ToString();
  return c;
}

inline nlohmann::json SmallSimRigJson() {
  nlohmann::json j = SimRigJson();
  ScaleCameraJson(j, 160, 120);
  return j;
}

}  // namespace er::test
