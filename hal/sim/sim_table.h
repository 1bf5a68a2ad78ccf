#pragma once
// The simulated table's mechanics: it integrates STEP pulses seen on the simulated GPIO lines
// (direction from DIR, only while ENABLE is asserted), can be told to lose steps, has backlash,
// rings for a moment after motion, and asserts the index sensor near 0 degrees.
//
// Line levels on the chip are physical; the table applies each line's active_low from the
// config. DIR asserted means counter-clockwise (increasing angle). Angles are not wrapped.
#include <mutex>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/sim/sim_gpio.h"

namespace er::hal::sim {

class SimTable {
 public:
  // Half-width of the window around 0 degrees (mod 360) in which the index sensor is asserted.
  static constexpr double kIndexHalfWidthDeg = 0.5;
  // The settling oscillation stays below this after config.turntable.settle_ms.
  static constexpr double kSettledToleranceDeg = 0.005;

  // Connects to the chip's lines named by config.turntable (step/dir/enable/index); lines that
  // are not "sim" lines are left alone.
  SimTable(const RigConfig& config, SimGpioChip& chip);

  // The true table angle (degrees) at time t, including settling oscillation after a move.
  // Times before the last step return the rest angle (no history is kept).
  double TrueAngleAt(Nanos t) const;
  // The angle the table has reached once settled (no oscillation).
  double RestAngle() const;
  // The output angle for a mechanism angle: sim.eccentricity_deg of once-per-turn run-out.
  double RunOut(double deg) const;
  // STEP pulses received while enabled (moved, swallowed by backlash or missed).
  long long StepsSeen() const;
  long long StepsMissed() const;
  // Injects faults: miss one pulse every n (0 = never).
  void SetMissStepEvery(int n);
  // When the last pulse arrived (0: never).
  Nanos LastStepAt() const;

 private:
  void OnStep(bool value, Nanos t);
  bool Logical(int offset, bool active_low) const;
  void UpdateIndex(Nanos t);  // with mu_ held

  mutable std::mutex mu_;
  SimGpioChip& chip_;
  double deg_per_microstep_;
  int dir_offset_ = -1, enable_offset_ = -1, index_offset_ = -1;
  bool step_active_low_ = false, dir_active_low_ = false, enable_active_low_ = false,
       index_active_low_ = false;
  double backlash_deg_ = 0;
  double eccentricity_deg_ = 0;  // once-per-revolution angle error of the output (gear run-out)
  double settle_ms_ = 150;
  int miss_every_ = 0;
  long long pulses_ = 0, steps_ = 0, missed_ = 0;
  bool step_level_ = false;     // logical STEP level, to find rising edges
  double angle_deg_ = 0;        // rest angle of the mechanism (before the run-out)
  int last_dir_ = 0;
  double backlash_left_deg_ = 0;  // play still to take up after a reversal
  bool index_asserted_ = false;
  Nanos last_step_ns_ = 0;
  double last_step_speed_dps_ = 0;  // peak speed of the move that ended with the last step
};

}  // namespace er::hal::sim
