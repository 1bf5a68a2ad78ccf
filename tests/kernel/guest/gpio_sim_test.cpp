// Runs inside the kernel-driver test guest (tests/kernel/): the libgpiod backend against the
// real gpio-sim driver. The checker reads what the kernel did, not what the backend believes it
// did: STEP edges from the kernel's gpio_value trace, levels from gpio-sim's sim_gpioN/value, and
// inputs are driven through sim_gpioN/pull. Skips outside such a guest.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <thread>
#include <vector>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/drivers/gpio_button.h"
#include "hal/drivers/step_profile.h"
#include "hal/drivers/stepper_turntable.h"
#include "hal/gpiod/gpiod_line.h"
#include "tests/kernel/guest/gpiod_line_config.h"
#include "tests/kernel/guest/sensor_emulator.h"

namespace er::hal {
namespace {

namespace fs = std::filesystem;
using guest::GpiodLine;

#define REQUIRE_GPIO_SIM()                                                        \
  const fs::path chip_dir = guest::SimChip();                                     \
  if (chip_dir.empty()) GTEST_SKIP() << "no gpio-sim chip (runs in the kernel-test guest)"; \
  const std::string chip = chip_dir.filename().string()

int ReadSim(const fs::path& chip_dir, int offset) {
  std::ifstream f(chip_dir / ("sim_gpio" + std::to_string(offset)) / "value");
  int v = -1;
  f >> v;
  return v;
}

void SetPull(const fs::path& chip_dir, int offset, bool up) {
  std::ofstream f(chip_dir / ("sim_gpio" + std::to_string(offset)) / "pull");
  f << (up ? "pull-up" : "pull-down");
}

// Records the kernel's own log of every value set on a GPIO line (the gpio_value tracepoint,
// which gpiolib fires for each line a request drives), stamped with CLOCK_MONOTONIC. Sampling
// the sim attributes from user space misses pulses whenever an emulated CPU stalls; the trace
// does not.
class EdgeRecorder {
 public:
  static constexpr const char* kTrace = "/sys/kernel/tracing";
  // `gpio` is the line's global number (chip base + offset).
  explicit EdgeRecorder(int gpio) : gpio_(gpio) {
    Write("tracing_on", "0");
    Write("trace_clock", "mono");
    Write("trace", "");
    Write("events/gpio/gpio_value/enable", "1");
    Write("tracing_on", "1");
  }
  ~EdgeRecorder() { Write("tracing_on", "0"); }
  static bool Available() { return fs::exists(fs::path(kTrace) / "events/gpio/gpio_value"); }
  // Times of the rising edges (a set to 1 after a set to 0), in ns of CLOCK_MONOTONIC.
  std::vector<Nanos> Stop() {
    Write("tracing_on", "0");
    std::ifstream f(fs::path(kTrace) / "trace");
    std::vector<Nanos> rising;
    int level = 0;
    for (std::string line; std::getline(f, line);) {
      guest::GpioSet set;
      if (!guest::ParseGpioSet(line, set) || set.gpio != gpio_) continue;
      if (set.value == 1 && level == 0) rising.push_back(static_cast<Nanos>(set.seconds * 1e9));
      level = set.value;
    }
    return rising;
  }

 private:
  static void Write(const std::string& file, const std::string& text) {
    std::ofstream(fs::path(kTrace) / file) << text;
  }
  int gpio_;
};


constexpr int kStep = 0, kDir = 1, kEnable = 2, kIndex = 3, kButton = 7;

TEST(GuestGpio, StepperDrivesStepDirEnableOnGpioSim) {
  REQUIRE_GPIO_SIM();
  // 200 full steps per table turn at up to 50 steps/s: an emulated CPU keeps such a ramp.
  TurntableConfig tc;
  tc.steps_per_rev = 200;
  tc.microsteps = 1;
  tc.gear_ratio = 1.0;
  tc.max_speed_dps = 90.0;   // 50 steps/s
  tc.accel_dps2 = 180.0;     // 100 steps/s^2
  tc.pulse_us = 2000.0;
  tc.settle_ms = 10.0;
  std::unique_ptr<DigitalOutput> step, dir, enable;
  LineConfig en = GpiodLine(chip, kEnable, "output");
  en.active_low = true;
  ASSERT_TRUE(OpenGpiodOutput("step", GpiodLine(chip, kStep, "output"), step).ok());
  ASSERT_TRUE(OpenGpiodOutput("dir", GpiodLine(chip, kDir, "output"), dir).ok());
  ASSERT_TRUE(OpenGpiodOutput("enable", en, enable).ok());
  RealClock clock;
  StepperTurntable table(tc, std::move(step), std::move(dir), std::move(enable), nullptr, clock);

  ASSERT_TRUE(table.Enable(true).ok());
  EXPECT_EQ(ReadSim(chip_dir, kEnable), 0) << "ENABLE is active-low: enabled drives it low";

  const long long steps = 50;  // 90 degrees
  const std::vector<Nanos> plan = TrapezoidStepTimes(steps, 50.0, 100.0);
  ASSERT_TRUE(EdgeRecorder::Available()) << "the guest mounts tracefs at /sys/kernel/tracing";
  const int base = er::guest::SimChipBase();
  ASSERT_GE(base, 0) << "no /sys/class/gpio chip labelled rig-bank0";
  std::vector<Nanos> rising;
  {
    EdgeRecorder rec(base + kStep);
    ASSERT_TRUE(table.MoveTo(90.0).ok());
    EXPECT_EQ(ReadSim(chip_dir, kDir), 1) << "forward move: DIR high";
    Nanos settled = 0;
    ASSERT_TRUE(table.WaitSettled(settled).ok());
    rising = rec.Stop();
  }
  ASSERT_EQ(static_cast<long long>(rising.size()), steps) << "STEP rising edges the kernel made";
  EXPECT_EQ(table.Position(), steps);

  // The ramp: the kernel saw the planned spacing. Each edge's lag behind the plan is compared with
  // the median lag, not with the first edge's: measured from the first edge, one late first pulse
  // put all 49 others 2.8 ms off the plan (yet within 0.07 ms of each other), and 12 ms off on a
  // loaded host. The sampler and the emulated CPU add jitter, so the bounds are milliseconds.
  std::vector<double> lag_ms, err_ms, gap_err_ms;
  for (std::size_t i = 0; i < rising.size(); ++i) {
    lag_ms.push_back(static_cast<double>(rising[i] - plan[i]) / 1e6);
    if (i > 0)
      gap_err_ms.push_back(std::abs(static_cast<double>((rising[i] - rising[i - 1]) - (plan[i] - plan[i - 1]))) / 1e6);
  }
  std::vector<double> sorted_lag = lag_ms;
  std::sort(sorted_lag.begin(), sorted_lag.end());
  const double median_lag = sorted_lag[sorted_lag.size() / 2];
  for (double l : lag_ms) err_ms.push_back(std::abs(l - median_lag));
  std::sort(err_ms.begin(), err_ms.end());
  std::sort(gap_err_ms.begin(), gap_err_ms.end());
  // In the group's gtest JSON (build/kernel-share/gpio/out/gpio.json), to see the margin on a loaded host.
  RecordProperty("edge_median_ms", std::to_string(err_ms[err_ms.size() / 2]));
  RecordProperty("edge_worst_ms", std::to_string(err_ms.back()));
  RecordProperty("interval_median_ms", std::to_string(gap_err_ms[gap_err_ms.size() / 2]));
  RecordProperty("interval_worst_ms", std::to_string(gap_err_ms.back()));
  RecordProperty("first_lag_ms", std::to_string(lag_ms[0] - median_lag));
  EXPECT_LT(err_ms[err_ms.size() / 2], 5.0) << "median |edge lag - median lag| (ms)";
  EXPECT_LT(err_ms.back(), 40.0) << "worst |edge lag - median lag| (ms)";
  const double first_ms = static_cast<double>(rising[1] - rising[0]) / 1e6;
  const double mid_ms = static_cast<double>(rising[steps / 2 + 1] - rising[steps / 2]) / 1e6;
  EXPECT_GT(first_ms, 1.5 * mid_ms) << "accelerating: the first interval is the longest";
  EXPECT_GT(mid_ms, 20.0 * 0.7) << "cruise at 50 steps/s: never much faster than 20 ms";

  {
    EdgeRecorder rec(base + kStep);
    ASSERT_TRUE(table.MoveTo(0.0).ok());
    EXPECT_EQ(ReadSim(chip_dir, kDir), 0) << "backward move: DIR low";
    Nanos settled = 0;
    ASSERT_TRUE(table.WaitSettled(settled).ok());
    EXPECT_EQ(static_cast<long long>(rec.Stop().size()), steps);
  }
  EXPECT_EQ(table.Position(), 0);
  ASSERT_TRUE(table.Enable(false).ok());
  EXPECT_EQ(ReadSim(chip_dir, kEnable), 1) << "disabled: ENABLE high";
}

TEST(GuestGpio, IndexInputEdgesCarryKernelTimestamps) {
  REQUIRE_GPIO_SIM();
  SetPull(chip_dir, kIndex, false);
  std::unique_ptr<DigitalInput> index;
  ASSERT_TRUE(OpenGpiodInput("index", GpiodLine(chip, kIndex, "input"), index).ok());
  RealClock clock;
  const Nanos before = clock.Now();
  SetPull(chip_dir, kIndex, true);
  Edge up, down;
  ASSERT_TRUE(index->WaitEdge(Ms(2000), up).ok());
  SetPull(chip_dir, kIndex, false);
  ASSERT_TRUE(index->WaitEdge(Ms(2000), down).ok());
  EXPECT_TRUE(up.rising);
  EXPECT_FALSE(down.rising);
  EXPECT_GE(up.timestamp, before) << "edge timestamps are CLOCK_MONOTONIC";
  EXPECT_GT(down.timestamp, up.timestamp);
  EXPECT_LE(down.timestamp, clock.Now());
  bool v = true;
  ASSERT_TRUE(index->Read(v).ok());
  EXPECT_FALSE(v);
}

TEST(GuestGpio, ButtonPressesThroughPullAreDebounced) {
  REQUIRE_GPIO_SIM();
  LineConfig l = GpiodLine(chip, kButton, "input");
  l.active_low = true;
  l.bias = "pull-up";
  std::unique_ptr<DigitalInput> line;
  ASSERT_TRUE(OpenGpiodInput("button", l, line).ok());
  SetPull(chip_dir, kButton, true);  // released
  ButtonConfig bc;
  bc.debounce_ms = 30;
  bc.long_press_ms = 800;
  RealClock clock;
  GpioButton button(bc, std::move(line), clock);

  // A bouncing short press: three chatters within 6 ms, held 250 ms, released.
  std::thread presser([&] {
    for (int i = 0; i < 3; ++i) {
      SetPull(chip_dir, kButton, false);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      SetPull(chip_dir, kButton, true);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    SetPull(chip_dir, kButton, false);
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    SetPull(chip_dir, kButton, true);
  });
  Press p = Press::kLong;
  const Status s = button.WaitPress(Ms(3000), p);
  presser.join();
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(p, Press::kShort);

  // Nothing else queued: the chatter did not become extra presses.
  EXPECT_EQ(button.WaitPress(Ms(200), p).code(), Code::kTimeout);

  // A long press is reported once held past long_press_ms.
  std::thread holder([&] {
    SetPull(chip_dir, kButton, false);
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    SetPull(chip_dir, kButton, true);
  });
  const Status s2 = button.WaitPress(Ms(3000), p);
  holder.join();
  ASSERT_TRUE(s2.ok()) << s2.ToString();
  EXPECT_EQ(p, Press::kLong);
}

}  // namespace
}  // namespace er::hal
