#pragma once
// A small simulated rig for the sequencer tests: rig-config/sim.json with a 160x120 camera, a
// 40x30 range grid, one ray per pixel and a few short profiles, on a VirtualClock.
#include <fstream>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "common/clock.h"
#include "common/rig_config.h"
#include "firmware/spool.h"
#include "hal/rig_devices.h"
#include "hal/sim/sim_world.h"
#include "test_util.h"
#include "tests/support/small_sim_json.h"

namespace er::test {

inline nlohmann::json SmallSimConfigJson(const std::string& spool_dir) {
  nlohmann::json j = test::SmallSimRigJson();
  j["range_scanner"]["rows"] = 30;
  j["range_scanner"]["cols"] = 40;
  j["calibration"]["scanner"]["intrinsics"] = {
      {"width", 40}, {"height", 30}, {"fx", 52.5}, {"fy", 52.5}, {"cx", 20.0}, {"cy", 15.0}};
  j["sim"]["supersample"] = 1;
  // sim.json gives the demo rig a real rig's errors (backlash, run-out, calibration off); the
  // sequencer tests check tags against true angles, so they run on perfect mechanics.
  j["sim"]["backlash_deg"] = 0.0;
  j["sim"]["eccentricity_deg"] = 0.0;
  j["sim"].erase("true_cam_from_table");
  j["uplink"]["spool_dir"] = spool_dir;
  j["profiles"] = {
      {"default",
       {{"passes",
         {{{"pass", "range"}, {"count", 3}, {"step_deg", 120.0}},
          {{"pass", "colour"}, {"count", 6}, {"step_deg", 60.0}, {"lights", {0}}}}}}},
      {"two-lights",
       {{"passes",
         {{{"pass", "colour"}, {"count", 2}, {"step_deg", 30.0}, {"start_deg", 15.0},
           {"lights", {1, 0}}}}}}},
      {"long",
       {{"passes", {{{"pass", "colour"}, {"count", 40}, {"step_deg", 9.0}, {"lights", {0}}}}}}}};
  return j;
}

struct SimRig {
  TempDir tmp;
  RigConfig config;
  VirtualClock clock;
  std::shared_ptr<hal::sim::SimWorld> world;
  hal::RigDevices devices;
  std::unique_ptr<Spool> spool;

  // Fails the calling test (ASSERT) when the sim cannot be built.
  void Open(const nlohmann::json& j) {
    Status s = ParseRigConfig(j, config, "test-rig");
    ASSERT_TRUE(s.ok()) << s.ToString();
    s = hal::sim::SimWorld::Create(config, clock, world);
    ASSERT_TRUE(s.ok()) << s.ToString();
    s = hal::OpenRigDevices(world, devices);
    ASSERT_TRUE(s.ok()) << s.ToString();
    spool = OpenSpool(config.uplink.spool_dir);
    ASSERT_TRUE(spool);
  }
  void Open() { Open(SmallSimConfigJson(tmp.path() + "/spool")); }
};

}  // namespace er::test
