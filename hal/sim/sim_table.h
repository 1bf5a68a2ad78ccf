#pragma once
// The simulated table's mechanics: it integrates STEP pulses seen on the simulated GPIO lines
// (direction from DIR, only while ENABLE is asserted), can be told to lose steps, has backlash,
// rings for a moment after motion, and asserts the index sensor near 0 degrees.
#include <mutex>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/sim/sim_gpio.h"

namespace er::hal::sim {

class SimTable {
 public:
  // Connects to the chip's lines named by config.turntable (step/dir/enable/index).
  SimTable(const RigConfig& config, SimGpioChip& chip);

  // The true table angle (degrees) at time t, including settling oscillation after a move.
  double TrueAngleAt(Nanos t) const;
  // The angle the table has reached once settled (no oscillation).
  double RestAngle() const;
  long long StepsSeen() const;
  long long StepsMissed() const;
  // Injects faults: miss one pulse every n (0 = never).
  void SetMissStepEvery(int n);

 private:
  void OnStep(bool value, Nanos t);

  mutable std::mutex mu_;
  SimGpioChip& chip_;
  double deg_per_microstep_;
  int dir_offset_ = -1, enable_offset_ = -1, index_offset_ = -1;
  double backlash_deg_ = 0;
  int miss_every_ = 0;
  long long pulses_ = 0, steps_ = 0, missed_ = 0;
  double angle_deg_ = 0;        // rest angle of the mechanism
  int last_dir_ = 0;
  Nanos last_step_ns_ = 0;
  double last_step_speed_dps_ = 0;
};

}  // namespace er::hal::sim
