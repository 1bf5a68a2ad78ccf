#pragma once
// rig-config/sim.json as JSON with a 160x120 colour camera (intrinsics scaled to match): the
// small simulated rig the sequencer, cell and line-laser tests start from.
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace er::test {

inline nlohmann::json SmallSimRigJson() {
  nlohmann::json j;
  std::ifstream in(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json");
  in >> j;
  j["camera"]["width"] = 160;
  j["camera"]["height"] = 120;
  j["calibration"]["camera"]["intrinsics"] = {
      {"width", 160}, {"height", 120}, {"fx", 225.0}, {"fy", 225.0}, {"cx", 80.0}, {"cy", 60.0}};
  return j;
}

}  // namespace er::test
