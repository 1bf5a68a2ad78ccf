#pragma once
// rig-config/sim.json for the HAL tests, optionally on perfect mechanics.
#include <gtest/gtest.h>

#include "common/rig_config.h"
#include "tests/support/small_sim_json.h"

namespace er::test {

// sim.json calibrated, with the dense range scanner (small_sim_json.h SimRigConfig).
inline RigConfig LoadSimRigConfig() { return SimRigConfig(); }

// sim.json gives the demo rig a real rig's table errors (backlash, run-out); tests about step
// integration or rendering at the table's true angle switch them off (the errors have their own
// tests).
inline RigConfig PerfectMechanicsConfig() {
  RigConfig c = LoadSimRigConfig();
  c.sim.backlash_deg = 0.0;
  c.sim.eccentricity_deg = 0.0;
  return c;
}

}  // namespace er::test
