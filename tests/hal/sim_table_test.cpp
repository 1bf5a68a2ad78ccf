#include "hal/sim/sim_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "common/rig_config.h"
#include "tests/hal/sim_rig_config.h"

namespace er::hal::sim {
namespace {

// Perfect mechanics, and the recorded calibration equal to the truth.
RigConfig SimConfig() {
  RigConfig c = test::PerfectMechanicsConfig();
  c.sim.true_cam_from_table.reset();
  return c;
}

// The table on its own chip, driven line by line as a stepper driver would be.
struct Bench {
  explicit Bench(RigConfig c) : config(std::move(c)), chip("sim0", clock), table(config, chip) {
    auto open = [&](const std::string& key) {
      const LineConfig& l = config.lines.at(key);
      return chip.OpenOutput(l.offset, key, l.active_low);
    };
    step = open("step");
    dir = open("dir");
    enable = open("enable");
    const LineConfig& idx = config.lines.at("index");
    index = chip.OpenInput(idx.offset, "index", idx.active_low);
    EXPECT_TRUE(enable->Set(true).ok());
  }
  // n pulses in direction `forward`, one every `interval`.
  void Pulse(long long n, bool forward, Nanos interval = Ms(1)) {
    EXPECT_TRUE(dir->Set(forward).ok());
    for (long long i = 0; i < n; ++i) {
      clock.Advance(interval);
      EXPECT_TRUE(step->Set(true).ok());
      EXPECT_TRUE(step->Set(false).ok());
    }
  }
  bool Index() {
    bool v = false;
    EXPECT_TRUE(index->Read(v).ok());
    return v;
  }
  double DegPerStep() const {
    const TurntableConfig& t = config.turntable;
    return 360.0 / (t.steps_per_rev * t.microsteps * t.gear_ratio);
  }

  RigConfig config;
  VirtualClock clock;
  SimGpioChip chip;
  SimTable table;
  std::unique_ptr<DigitalOutput> step, dir, enable;
  std::unique_ptr<DigitalInput> index;
};

TEST(SimTable, IntegratesStepsInBothDirections) {
  Bench b(SimConfig());
  const double d = b.DegPerStep();
  EXPECT_NEAR(d, 360.0 / (200 * 16 * 4.0), 1e-12);
  b.Pulse(1000, true);
  EXPECT_NEAR(b.table.RestAngle(), 1000 * d, 1e-9);
  b.Pulse(1400, false);
  EXPECT_NEAR(b.table.RestAngle(), -400 * d, 1e-9);
  EXPECT_EQ(b.table.StepsSeen(), 2400);
  EXPECT_EQ(b.table.StepsMissed(), 0);
}

TEST(SimTable, IgnoresPulsesWhileDisabled) {
  Bench b(SimConfig());
  ASSERT_TRUE(b.enable->Set(false).ok());  // active-low line: physical high
  b.Pulse(100, true);
  EXPECT_EQ(b.table.StepsSeen(), 0);
  EXPECT_EQ(b.table.RestAngle(), 0.0);
  ASSERT_TRUE(b.enable->Set(true).ok());
  b.Pulse(100, true);
  EXPECT_EQ(b.table.StepsSeen(), 100);
}

TEST(SimTable, MissesEveryNthPulse) {
  Bench b(SimConfig());
  b.table.SetMissStepEvery(100);
  b.Pulse(1000, true);
  EXPECT_EQ(b.table.StepsSeen(), 1000);
  EXPECT_EQ(b.table.StepsMissed(), 10);
  EXPECT_NEAR(b.table.RestAngle(), 990 * b.DegPerStep(), 1e-9);
}

TEST(SimTable, BacklashSwallowsMotionAfterReversal) {
  RigConfig c = SimConfig();
  c.sim.backlash_deg = 0.5;
  Bench b(c);
  const double d = b.DegPerStep();
  b.Pulse(1000, true);
  EXPECT_NEAR(b.table.RestAngle(), 1000 * d, 1e-9);  // no reversal yet: no loss
  b.Pulse(1000, false);
  // Back where it started, short by the play in the drive.
  EXPECT_NEAR(b.table.RestAngle(), 0.5, d);
  b.Pulse(500, false);  // same direction: every step moves
  EXPECT_NEAR(b.table.RestAngle(), 0.5 - 500 * d, d);
  b.Pulse(500, true);
  EXPECT_NEAR(b.table.RestAngle(), 0.0, 2 * d);  // reversed again: the play once more
}

TEST(SimTable, IndexAssertsNearZeroEveryRevolution) {
  Bench b(SimConfig());
  const double d = b.DegPerStep();
  EXPECT_TRUE(b.Index());  // powered on at 0
  const long long inside = static_cast<long long>(0.4 / d);
  const long long outside = static_cast<long long>(std::ceil(0.6 / d));
  b.Pulse(inside, true);
  EXPECT_TRUE(b.Index());
  b.Pulse(outside - inside, true);
  EXPECT_FALSE(b.Index());
  Edge e;
  ASSERT_TRUE(b.index->WaitEdge(0, e).ok());
  EXPECT_FALSE(e.rising);
  const long long rev = std::llround(360.0 / d);
  b.Pulse(rev - 2 * outside, true, Ms(0.2));  // to 360 - 0.6 deg
  EXPECT_FALSE(b.Index());
  b.Pulse(outside - inside, true);  // to 360 - 0.4 deg
  EXPECT_TRUE(b.Index());
  ASSERT_TRUE(b.index->WaitEdge(0, e).ok());
  EXPECT_TRUE(e.rising);
  b.Pulse(rev / 2, false, Ms(0.2));  // at 180
  EXPECT_FALSE(b.Index());
}

TEST(SimTable, RingsAfterAFastMoveAndSettlesWithinSettleMs) {
  Bench b(SimConfig());
  const double d = b.DegPerStep();
  const double dps = b.config.turntable.max_speed_dps;
  b.Pulse(2000, true, static_cast<Nanos>(d / dps * 1e9));
  const Nanos last = b.table.LastStepAt();
  const double rest = b.table.RestAngle();
  EXPECT_NEAR(rest, 2000 * d, 1e-9);
  double early = 0;
  for (double ms = 0; ms < 30; ms += 1)
    early = std::max(early, std::fabs(b.table.TrueAngleAt(last + Ms(ms)) - rest));
  EXPECT_GT(early, 0.1);  // a frame taken now would be visibly off
  const Nanos settle = Ms(b.config.turntable.settle_ms);
  for (double ms = 0; ms < 500; ms += 0.5) {
    EXPECT_LT(std::fabs(b.table.TrueAngleAt(last + settle + Ms(ms)) - rest),
              SimTable::kSettledToleranceDeg);
  }
}

}  // namespace
}  // namespace er::hal::sim
