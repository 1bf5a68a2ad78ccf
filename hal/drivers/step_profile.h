#pragma once
// A trapezoidal velocity profile as absolute step times: accelerate at a constant rate, cruise at
// the top speed, decelerate symmetrically (a triangle when the move is too short to reach it).
#include <vector>

#include "common/clock.h"

namespace er::hal {

// Times (from the start of the move) at which steps 1..n fire: step i fires when the ideal
// continuous profile reaches position i, so intervals shrink while accelerating and no interval
// is shorter than 1 / max_steps_per_s. Empty for n <= 0.
std::vector<Nanos> TrapezoidStepTimes(long long n, double max_steps_per_s,
                                      double accel_steps_per_s2);

// Steps 1..n at a constant rate (homing crawls so).
std::vector<Nanos> ConstantStepTimes(long long n, double steps_per_s);

}  // namespace er::hal
