#include "hal/drivers/gpio_button.h"

#include <gtest/gtest.h>

#include <thread>

#include "hal/sim/sim_gpio.h"

namespace er::hal {
namespace {

constexpr int kLine = 7;

// An active-low button with a pull-up, as in sim.json: pressed = physical low.
struct Bench {
  explicit Bench(Clock& c) : clock(c), chip("sim0", clock) {
    chip.InitInput(kLine, true);
    config.debounce_ms = 30;
    config.long_press_ms = 1500;
    button = std::make_unique<GpioButton>(config, chip.OpenInput(kLine, "button", true), clock);
  }
  void Level(bool pressed, Nanos t) { chip.DriveInput(kLine, !pressed, t); }
  // A press at t held for `held`, with contact bounce at both ends.
  void BouncyPress(Nanos t, Nanos held) {
    Level(true, t);
    Level(false, t + Ms(1));
    Level(true, t + Ms(2));
    Level(false, t + Ms(4));
    Level(true, t + Ms(5));
    Level(false, t + held);
    Level(true, t + held + Ms(2));
    Level(false, t + held + Ms(3));
  }

  Clock& clock;
  sim::SimGpioChip chip;
  ButtonConfig config;
  std::unique_ptr<GpioButton> button;
};

TEST(GpioButton, BouncesAreIgnored) {
  VirtualClock clock;
  Bench b(clock);
  const Nanos t0 = clock.Now();
  b.BouncyPress(t0 + Ms(100), Ms(300));
  Press p = Press::kLong;
  ASSERT_TRUE(b.button->WaitPress(Ms(5000), p).ok());
  EXPECT_EQ(p, Press::kShort);
  // The bounces made no second press.
  EXPECT_EQ(b.button->WaitPress(Ms(5000), p).code(), Code::kTimeout);
}

TEST(GpioButton, GlitchShorterThanDebounceIsNoPress) {
  VirtualClock clock;
  Bench b(clock);
  const Nanos t0 = clock.Now();
  b.Level(true, t0 + Ms(100));
  b.Level(false, t0 + Ms(110));
  Press p;
  EXPECT_EQ(b.button->WaitPress(Ms(3000), p).code(), Code::kTimeout);
}

TEST(GpioButton, ShortAndLongPresses) {
  VirtualClock clock;
  Bench b(clock);
  const Nanos t0 = clock.Now();
  b.BouncyPress(t0 + Ms(100), Ms(1400));
  b.BouncyPress(t0 + Ms(3000), Ms(1600));
  Press p = Press::kLong;
  ASSERT_TRUE(b.button->WaitPress(Ms(10000), p).ok());
  EXPECT_EQ(p, Press::kShort);
  ASSERT_TRUE(b.button->WaitPress(Ms(10000), p).ok());
  EXPECT_EQ(p, Press::kLong);
}

TEST(GpioButton, LongPressIsReportedWhileStillHeld) {
  VirtualClock clock;
  Bench b(clock);
  const Nanos t0 = clock.Now();
  const Nanos press = t0 + Ms(100), release = t0 + Ms(4000);
  b.BouncyPress(press, release - press);
  // A bounce while held must not end the press.
  b.Level(false, press + Ms(600));
  b.Level(true, press + Ms(603));
  Press p = Press::kShort;
  ASSERT_TRUE(b.button->WaitPress(Ms(10000), p).ok());
  EXPECT_EQ(p, Press::kLong);
  EXPECT_GE(clock.Now(), press + Ms(1500));
  EXPECT_LT(clock.Now(), release);
  // The release that follows is not a press.
  EXPECT_EQ(b.button->WaitPress(Ms(10000), p).code(), Code::kTimeout);
  // A later press is.
  b.BouncyPress(clock.Now() + Ms(50), Ms(200));
  ASSERT_TRUE(b.button->WaitPress(Ms(10000), p).ok());
  EXPECT_EQ(p, Press::kShort);
}

TEST(GpioButton, RealClockPressFromAnotherThread) {
  RealClock clock;
  Bench b(clock);
  std::thread person([&] {
    clock.SleepFor(Ms(20));
    b.Level(true, clock.Now());
    clock.SleepFor(Ms(120));
    b.Level(false, clock.Now());
  });
  Press p = Press::kLong;
  Status s = b.button->WaitPress(Ms(3000), p);
  person.join();
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(p, Press::kShort);
}

}  // namespace
}  // namespace er::hal
