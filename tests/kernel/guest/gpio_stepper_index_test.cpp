// Runs inside the kernel-driver test guest: StepperTurntable's homing and once-per-revolution
// index check, with every line a real gpio-sim line driven through libgpiod. The "table" is the
// sensor emulator (sensor_emulator.h), a thread in this process that follows the STEP/DIR
// values the kernel logs and drives the index input through sim_gpioN/pull; it can "lose" STEP
// edges (the table slipped) to check lost-step recovery. Skips outside such a guest.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/drivers/stepper_turntable.h"
#include "hal/gpiod/gpiod_line.h"
#include "tests/kernel/guest/gpiod_line_config.h"
#include "tests/kernel/guest/sensor_emulator.h"

namespace er::hal {
namespace {

namespace fs = std::filesystem;
using guest::GpiodLine;
using guest::SensorEmulator;
using guest::SimChip;
using guest::SimChipBase;

constexpr int kStep = 0, kDir = 1, kIndex = 3;

TEST(GuestGpio, IndexSensorHomesAndChecksEachRevolution) {
  const fs::path chip_dir = SimChip();
  if (chip_dir.empty()) GTEST_SKIP() << "no gpio-sim chip (runs in the kernel-test guest)";
  const std::string chip = chip_dir.filename().string();
  const int base = SimChipBase();
  ASSERT_GE(base, 0) << "no /sys/class/gpio chip labelled rig-bank0";

  // 200 whole steps per turn (1.8 deg). Slow on purpose: under TCG on a loaded host the
  // emulator's wake-up from trace_pipe takes milliseconds to tens of milliseconds. The 20 ms
  // STEP high time is how long the stepper waits after an edge before it reads the index while
  // homing, so an emulator faster than that makes homing exact; cruise (20 steps/s, 50 ms a
  // step) and the homing crawl (15 deg/s, 120 ms a step) leave a late emulator a whole step
  // interval before its edge is attributed to the wrong step.
  TurntableConfig tc;
  tc.steps_per_rev = 200;
  tc.microsteps = 1;
  tc.gear_ratio = 1.0;
  tc.max_speed_dps = 36.0;
  tc.accel_dps2 = 72.0;
  tc.pulse_us = 20000.0;
  tc.settle_ms = 10.0;
  tc.timeout_ms = 60000.0;
  // A late emulator shifts one index edge by at most a step against the homing reference: that
  // is tolerated (2 deg = 1 step); the 12 steps lost below are not.
  tc.index_tolerance_deg = 2.0;
  const long long rev = 200, half_width = 3;  // index window: 7 steps around 0
  const long long kStepTol = 1;               // emulator lateness, in steps (see above)

  std::unique_ptr<DigitalOutput> step, dir;
  std::unique_ptr<DigitalInput> index;
  // Emulator first: it sets the index line's pull to the start position's level before the
  // stepper's line request sees it.
  SensorEmulator emu(chip_dir, base + kStep, base + kDir, kIndex, rev, half_width, -15);
  ASSERT_TRUE(emu.ok()) << "tracing instance " << SensorEmulator::kInstance << " with trace_pipe";
  ASSERT_TRUE(OpenGpiodOutput("step", GpiodLine(chip, kStep, "output"), step).ok());
  ASSERT_TRUE(OpenGpiodOutput("dir", GpiodLine(chip, kDir, "output"), dir).ok());
  ASSERT_TRUE(OpenGpiodInput("index", GpiodLine(chip, kIndex, "input"), index).ok());
  RealClock clock;
  StepperTurntable table(tc, std::move(step), std::move(dir), nullptr, std::move(index), clock);
  ASSERT_TRUE(table.Enable(true).ok());
  const Nanos kSync = Ms(10000);

  // 1. Homing from 15 steps below the window: home (count 0) is the window's middle.
  Status s = table.Home();
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_TRUE(emu.Sync(kSync));
  const long long offset = emu.Position() - table.Position();  // table minus count: 0 when exact
  std::printf("[index-emu] homed: count %lld, emulated table %lld steps from the window centre, "
              "%lld STEP edges, worst index latency %.1f ms\n",
              table.Position(), emu.Position(), emu.Steps(), emu.WorstIndexLatencyMs());
  EXPECT_LE(std::llabs(offset), kStepTol) << "home is the index window's centre";
  EXPECT_GE(emu.IndexChanges(), 4) << "entered, left, re-entered from above, left again";
  EXPECT_LT(emu.Steps(), 40) << "a short crawl onto the window, not a search of a turn";

  // 2. One full revolution: the index passes once, where the count expects it.
  const long long steps0 = emu.Steps(), count0 = table.Position();
  ASSERT_TRUE(table.MoveTo(360.0).ok());
  ASSERT_TRUE(emu.Sync(kSync));
  EXPECT_EQ(table.Position(), 200);
  EXPECT_EQ(emu.Steps() - steps0, 200 - count0) << "STEP edges the kernel logged for the turn";
  EXPECT_EQ(emu.Position() - table.Position(), offset) << "no step lost on a whole turn";
  EXPECT_EQ(table.IndexChecks(), 1) << "the index passed once";
  EXPECT_EQ(table.IndexCorrections(), 0);
  EXPECT_EQ(table.MissedSteps(), 0);

  // 3. The table slips 12 steps on a move that does not reach the index: nothing can tell yet.
  const long long kLose = 12;
  emu.Lose(kLose);
  ASSERT_TRUE(table.MoveTo(510.0).ok());
  ASSERT_TRUE(emu.Sync(kSync));
  ASSERT_EQ(emu.Lost(), kLose);
  EXPECT_EQ(emu.Position() - table.Position(), offset - kLose);
  EXPECT_EQ(table.MissedSteps(), 0) << "no index passed since the slip";
  // The next move crosses the index: the check finds the 12 steps, re-anchors the count at the
  // index and the move still ends at the commanded angle on the emulated table.
  ASSERT_TRUE(table.MoveTo(750.0).ok());
  ASSERT_TRUE(emu.Sync(kSync));
  std::printf("[index-emu] after the slip: missed %lld (lost %lld), corrections %d, count %lld, "
              "emulated table %lld, worst index latency %.1f ms\n",
              table.MissedSteps(), emu.Lost(), table.IndexCorrections(), table.Position(),
              emu.Position(), emu.WorstIndexLatencyMs());
  EXPECT_EQ(table.IndexCorrections(), 1);
  EXPECT_LE(std::llabs(table.MissedSteps() - kLose), kStepTol);
  EXPECT_EQ(table.Position(), std::llround(750.0 / 1.8));
  EXPECT_LE(std::llabs(emu.Position() - table.Position() - offset), kStepTol)
      << "the count agrees with the table again";

  // 4. Back down through the index: the downward reference from homing holds, no new loss.
  const long long missed = table.MissedSteps();
  ASSERT_TRUE(table.MoveTo(690.0).ok());
  ASSERT_TRUE(emu.Sync(kSync));
  EXPECT_EQ(table.IndexChecks(), 3);
  EXPECT_EQ(table.IndexCorrections(), 1);
  EXPECT_EQ(table.MissedSteps(), missed);
  EXPECT_LE(std::llabs(emu.Position() - table.Position() - offset), kStepTol);

  // 5. Homing again, from 17 steps below the window two turns on: home is the window's centre
  // again (the count is reset, so compare modulo a turn).
  s = table.Home();
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_TRUE(emu.Sync(kSync));
  const long long d = emu.Position() - table.Position();
  EXPECT_LE(std::llabs(((d % rev) + rev + rev / 2) % rev - rev / 2), kStepTol)
      << "re-homed: table " << emu.Position() << ", count " << table.Position();
  EXPECT_EQ(table.MissedSteps(), missed) << "homing is not a once-per-revolution check";
  ASSERT_TRUE(table.Enable(false).ok());
}

}  // namespace
}  // namespace er::hal
