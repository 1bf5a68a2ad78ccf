#include "hal/drivers/stepper_turntable.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <vector>

#include "common/rig_config.h"
#include "tests/hal/sim_rig_config.h"
#include "hal/sim/sim_gpio.h"
#include "hal/sim/sim_table.h"

namespace er::hal {
namespace {

// Perfect mechanics, and the recorded calibration equal to the truth.
RigConfig SimConfig() {
  RigConfig c = test::PerfectMechanicsConfig();
  c.sim.true_cam_from_table.reset();
  return c;
}

// A StepperTurntable on the simulated lines of sim.json, with the simulated mechanics behind them
// and a probe that records every STEP rising edge.
struct Rig {
  explicit Rig(RigConfig c, Clock& clk, bool with_index = true)
      : config(std::move(c)), clock(clk), chip("sim0", clock), table(config, chip) {
    auto out = [&](const std::string& key) {
      const LineConfig& l = config.lines.at(key);
      return chip.OpenOutput(l.offset, key, l.active_low);
    };
    const LineConfig& idx = config.lines.at("index");
    chip.Listen(config.lines.at("step").offset, [this](bool v, Nanos t) {
      if (v && !step_level) step_times.push_back(t);
      step_level = v;
    });
    turntable = std::make_unique<StepperTurntable>(
        config.turntable, out("step"), out("dir"), out("enable"),
        with_index ? chip.OpenInput(idx.offset, "index", idx.active_low) : nullptr, clock);
  }
  double StepsPerDeg() const {
    const TurntableConfig& t = config.turntable;
    return t.steps_per_rev * t.microsteps * t.gear_ratio / 360.0;
  }

  RigConfig config;
  Clock& clock;
  sim::SimGpioChip chip;
  sim::SimTable table;
  std::unique_ptr<StepperTurntable> turntable;
  std::vector<Nanos> step_times;
  bool step_level = false;
};

double Wrap180(double a) { return std::remainder(a, 360.0); }

TEST(StepperTurntable, MoveFollowsTheTrapezoid) {
  VirtualClock clock;
  Rig rig(SimConfig(), clock);
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  const Nanos t0 = clock.Now();
  ASSERT_TRUE(rig.turntable->MoveTo(30).ok());
  const long long expected = std::llround(30 * rig.StepsPerDeg());
  ASSERT_EQ(static_cast<long long>(rig.step_times.size()), expected);
  EXPECT_EQ(rig.table.StepsSeen(), expected);

  const TurntableConfig& t = rig.config.turntable;
  const double cruise_s = 1.0 / (t.max_speed_dps * rig.StepsPerDeg());
  std::vector<double> intervals;
  for (std::size_t i = 1; i < rig.step_times.size(); ++i)
    intervals.push_back(static_cast<double>(rig.step_times[i] - rig.step_times[i - 1]) / 1e9);
  EXPECT_GT(intervals.front(), 3 * cruise_s);  // starts slow
  EXPECT_GT(intervals.back(), 3 * cruise_s);   // and ends slow
  const double fastest = *std::min_element(intervals.begin(), intervals.end());
  EXPECT_GE(fastest, cruise_s * 0.99);         // never over max speed
  EXPECT_LE(fastest, cruise_s * 1.01);         // 30 deg is long enough to reach it
  // The middle of the move is at cruise speed.
  EXPECT_NEAR(intervals[intervals.size() / 2], cruise_s, cruise_s * 0.01);
  // Duration of a trapezoid: v/a to ramp up and down, the rest at v.
  const double v = t.max_speed_dps, a = t.accel_dps2;
  const double ideal_s = v / a + 30.0 / v;
  EXPECT_NEAR(static_cast<double>(rig.step_times.back() - t0) / 1e9, ideal_s, 2e-3);
  // The ramp follows constant acceleration: position i at sqrt(2 i / a).
  const double a_steps = a * rig.StepsPerDeg();
  for (int i : {10, 100, 300}) {
    const double ti = static_cast<double>(rig.step_times[i - 1] - rig.step_times[0]) / 1e9;
    const double ideal = std::sqrt(2.0 * i / a_steps) - std::sqrt(2.0 / a_steps);
    EXPECT_NEAR(ti, ideal, 1e-4) << "step " << i;
  }
  EXPECT_NEAR(rig.turntable->MeasuredAngle(), 30.0, 0.5 / rig.StepsPerDeg());
  EXPECT_NEAR(rig.table.RestAngle(), rig.turntable->MeasuredAngle(), 1e-9);

  rig.step_times.clear();
  ASSERT_TRUE(rig.turntable->MoveTo(-10).ok());
  EXPECT_EQ(static_cast<long long>(rig.step_times.size()),
            expected + std::llround(10 * rig.StepsPerDeg()));
  EXPECT_NEAR(rig.table.RestAngle(), -10.0, 0.5 / rig.StepsPerDeg());
}

TEST(StepperTurntable, WaitSettledReturnsLastStepPlusSettleTime) {
  VirtualClock clock;
  Rig rig(SimConfig(), clock);
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  ASSERT_TRUE(rig.turntable->MoveTo(5).ok());
  Nanos settled = 0;
  ASSERT_TRUE(rig.turntable->WaitSettled(settled).ok());
  EXPECT_EQ(settled, rig.step_times.back() + Ms(rig.config.turntable.settle_ms));
  EXPECT_GE(clock.Now(), settled);
  EXPECT_NEAR(rig.table.TrueAngleAt(settled), rig.table.RestAngle(),
              sim::SimTable::kSettledToleranceDeg);
}

TEST(StepperTurntable, MissedStepsShowAsMeasuredVersusTrue) {
  VirtualClock clock;
  RigConfig c = SimConfig();
  c.sim.miss_step_every = 50;
  Rig rig(c, clock);
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  ASSERT_TRUE(rig.turntable->MoveTo(30).ok());
  const long long pulses = std::llround(30 * rig.StepsPerDeg());
  EXPECT_EQ(rig.table.StepsMissed(), pulses / 50);
  EXPECT_NEAR(rig.turntable->MeasuredAngle(), 30.0, 0.5 / rig.StepsPerDeg());
  EXPECT_NEAR(rig.turntable->MeasuredAngle() - rig.table.RestAngle(),
              static_cast<double>(pulses / 50) / rig.StepsPerDeg(), 1e-9);
}

TEST(StepperTurntable, HomeFindsTheIndexAndRecoversLostSteps) {
  VirtualClock clock;
  RigConfig c = SimConfig();
  c.sim.backlash_deg = 0.2;
  Rig rig(c, clock);
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  rig.table.SetMissStepEvery(20);
  ASSERT_TRUE(rig.turntable->MoveTo(100).ok());
  ASSERT_GT(std::fabs(rig.turntable->MeasuredAngle() - rig.table.RestAngle()), 4.0);
  rig.table.SetMissStepEvery(0);
  Status s = rig.turntable->Home();
  ASSERT_TRUE(s.ok()) << s.ToString();
  const double tol = 1.5 / rig.StepsPerDeg();
  EXPECT_NEAR(Wrap180(rig.table.RestAngle() - rig.turntable->MeasuredAngle()), 0.0, tol);
  // Home is 0: moving there puts the true table at 0 (up to the backlash of the reversal).
  ASSERT_TRUE(rig.turntable->MoveTo(0).ok());
  EXPECT_NEAR(Wrap180(rig.table.RestAngle()), c.sim.backlash_deg, 2 * tol);
}

TEST(StepperTurntable, HomeFromPowerOnOnTheIndex) {
  VirtualClock clock;
  Rig rig(SimConfig(), clock);
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  ASSERT_TRUE(rig.turntable->Home().ok());
  EXPECT_NEAR(rig.table.RestAngle(), rig.turntable->MeasuredAngle(), 1.5 / rig.StepsPerDeg());
  // It backed off and crossed the window once: a degree or two of travel, not a revolution.
  EXPECT_LT(static_cast<double>(rig.step_times.size()), 3 * rig.StepsPerDeg());
}

TEST(StepperTurntable, HomeWithoutIndexIsUnsupported) {
  VirtualClock clock;
  Rig rig(SimConfig(), clock, /*with_index=*/false);
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  EXPECT_EQ(rig.turntable->Home().code(), Code::kUnsupported);
}

TEST(StepperTurntable, RefusesToMoveWhileDisabledAndStopsOnHalt) {
  VirtualClock clock;
  Rig rig(SimConfig(), clock);
  EXPECT_EQ(rig.turntable->MoveTo(10).code(), Code::kInvalidArgument);
  EXPECT_TRUE(rig.step_times.empty());
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  // Abort from inside the move (as the button would from another thread).
  std::size_t halt_at = 100;
  rig.chip.Listen(rig.config.lines.at("step").offset, [&](bool v, Nanos) {
    if (v && rig.step_times.size() == halt_at) rig.turntable->Halt();
  });
  EXPECT_EQ(rig.turntable->MoveTo(10).code(), Code::kAborted);
  EXPECT_EQ(rig.step_times.size(), 100u);
  EXPECT_EQ(rig.turntable->Position(), 100);
  EXPECT_EQ(rig.turntable->MoveTo(10).code(), Code::kAborted);  // latched
  EXPECT_EQ(rig.step_times.size(), 100u);
  halt_at = 0;
  ASSERT_TRUE(rig.turntable->Enable(true).ok());  // clears the halt
  ASSERT_TRUE(rig.turntable->MoveTo(10).ok());
  EXPECT_NEAR(rig.turntable->MeasuredAngle(), 10.0, 0.5 / rig.StepsPerDeg());
}

TEST(StepperTurntable, PlaysOnARealClockThread) {
  RealClock clock;
  Rig rig(SimConfig(), clock);
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  const Nanos t0 = clock.Now();
  ASSERT_TRUE(rig.turntable->MoveTo(1.0).ok());
  const Nanos took = clock.Now() - t0;
  EXPECT_EQ(static_cast<long long>(rig.step_times.size()), std::llround(rig.StepsPerDeg()));
  // A 1 degree triangle: 2 sqrt(1 / a) seconds.
  const double ideal_s = 2 * std::sqrt(1.0 / rig.config.turntable.accel_dps2);
  EXPECT_GE(static_cast<double>(took) / 1e9, ideal_s * 0.99);
  EXPECT_LT(static_cast<double>(took) / 1e9, ideal_s + 0.5);
  EXPECT_NEAR(rig.table.RestAngle(), 1.0, 0.5 / rig.StepsPerDeg());
}

}  // namespace
}  // namespace er::hal

namespace er::hal {
namespace {

// Once per revolution: without lost steps the index agrees with the count in both directions;
// steps lost before a crossing are found there, counted and corrected, and the move still ends
// where it was commanded (the true table, not just the count).
// sim.json with the simulated drive's once-per-turn run-out off: it is an angle error no step
// count can see (calibration's business), and would hide what this test measures.
RigConfig SimConfigWithoutRunOut() {
  nlohmann::json j;
  std::ifstream(ER_SOURCE_DIR "/rig-config/sim.json") >> j;
  if (j["sim"].contains("eccentricity_deg")) j["sim"]["eccentricity_deg"] = 0.0;
  RigConfig c;
  Status s = ParseRigConfig(j, c, "sim.json");
  EXPECT_TRUE(s.ok()) << s.ToString();
  return c;
}

TEST(StepperTurntable, IndexCrossingFindsAndCorrectsLostSteps) {
  VirtualClock clock;
  RigConfig c = SimConfigWithoutRunOut();
  Rig rig(c, clock);
  const double b = c.sim.backlash_deg;
  const double tol = 1.5 / rig.StepsPerDeg();
  ASSERT_TRUE(rig.turntable->Enable(true).ok());
  ASSERT_TRUE(rig.turntable->Home().ok());
  // No faults: up and down through the index several times, no correction.
  for (double a : {370.0, 10.0, 380.0, -20.0, 5.0}) ASSERT_TRUE(rig.turntable->MoveTo(a).ok());
  EXPECT_GE(rig.turntable->IndexChecks(), 4);
  EXPECT_EQ(rig.turntable->IndexCorrections(), 0);
  EXPECT_EQ(rig.turntable->MissedSteps(), 0);

  // Lose steps on a move that does not cross the index: the count runs ahead of the table.
  rig.table.SetMissStepEvery(100);
  const long long missed0 = rig.table.StepsMissed();
  ASSERT_TRUE(rig.turntable->MoveTo(350).ok());
  const long long lost_up = rig.table.StepsMissed() - missed0;
  ASSERT_GT(lost_up, 100);
  EXPECT_GT(rig.turntable->MeasuredAngle() - rig.table.RestAngle(), 3.0);
  EXPECT_EQ(rig.turntable->MissedSteps(), 0) << "nothing can tell before the index passes";
  // The next move crosses the index: found, corrected, and the table really reaches 370.
  rig.table.SetMissStepEvery(0);
  ASSERT_TRUE(rig.turntable->MoveTo(370).ok());
  EXPECT_EQ(rig.turntable->IndexCorrections(), 1);
  EXPECT_NEAR(static_cast<double>(rig.turntable->MissedSteps()), static_cast<double>(lost_up), 1.0);
  EXPECT_NEAR(rig.turntable->MeasuredAngle(), 370.0, tol);
  EXPECT_NEAR(rig.table.RestAngle(), 370.0, tol);

  // The same downwards (the backlash of the reversal stays what it always is).
  rig.table.SetMissStepEvery(20);
  const long long missed1 = rig.table.StepsMissed();
  ASSERT_TRUE(rig.turntable->MoveTo(364).ok());
  const long long lost_down = rig.table.StepsMissed() - missed1;
  ASSERT_GT(lost_down, 5);
  rig.table.SetMissStepEvery(0);
  ASSERT_TRUE(rig.turntable->MoveTo(350).ok());
  EXPECT_EQ(rig.turntable->IndexCorrections(), 2);
  EXPECT_NEAR(static_cast<double>(rig.turntable->MissedSteps()),
              static_cast<double>(lost_up + lost_down), 2.0);
  EXPECT_NEAR(rig.turntable->MeasuredAngle(), 350.0, tol);
  EXPECT_NEAR(rig.table.RestAngle(), 350.0 + b, 2 * tol);
}

}  // namespace
}  // namespace er::hal
