// The status LED's three patterns on the simulated LED line, timed by the virtual clock, and
// driven by the sequencer's states through a scan and a fault.
#include "firmware/status_led.h"

#include <gtest/gtest.h>

#include "test_rig.h"

namespace er {
namespace {

// Ticks the LED every 5 ms of virtual time for `span` and counts the line's rising edges and
// the fraction of time it was on.
struct Trace {
  int rising = 0;
  double on_fraction = 0;
};
Trace Watch(test::SimRig& rig, StatusLed& led, Nanos span) {
  Trace t;
  bool last = rig.world->LineAsserted("led");
  int on = 0, samples = 0;
  for (Nanos end = rig.clock.Now() + span; rig.clock.Now() < end;) {
    rig.clock.Advance(5 * kNsPerMs);
    led.Tick();
    const bool now = rig.world->LineAsserted("led");
    t.rising += now && !last;
    on += now;
    ++samples;
    last = now;
  }
  t.on_fraction = static_cast<double>(on) / samples;
  return t;
}

TEST(StatusLed, IdleSteadyScanningFastBlinkFaultDoubleFlash) {
  test::SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  ASSERT_NE(rig.devices.status_led, nullptr);
  StatusLed led(*rig.devices.status_led, rig.clock);

  led.SetMode(LedMode::kIdle);
  EXPECT_TRUE(rig.world->LineAsserted("led"));
  Trace idle = Watch(rig, led, 2 * kNsPerSec);
  EXPECT_EQ(idle.rising, 0);
  EXPECT_DOUBLE_EQ(idle.on_fraction, 1.0);

  led.SetMode(LedMode::kScanning);
  Trace scan = Watch(rig, led, 2 * kNsPerSec);
  EXPECT_NEAR(scan.rising, 10, 1) << "5 Hz";
  EXPECT_NEAR(scan.on_fraction, 0.5, 0.05);

  led.SetMode(LedMode::kFault);
  Trace fault = Watch(rig, led, 2 * kNsPerSec);
  EXPECT_NEAR(fault.rising, 4, 1) << "two flashes a second";
  EXPECT_NEAR(fault.on_fraction, 0.2, 0.05);

  led.SetMode(LedMode::kOff);
  EXPECT_FALSE(rig.world->LineAsserted("led"));
}

TEST(StatusLed, FollowsTheSequencerThroughAScanAndAFault) {
  test::SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  StatusLed led(*rig.devices.status_led, rig.clock);
  led.SetMode(LedMode::kIdle);
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  seq.SetStateObserver([&](ScanState s) { led.SetMode(LedModeFor(s)); });
  int scanning_frames = 0, frames = 0;
  seq.SetFrameObserver([&](const FrameTag&) {
    ++frames;
    scanning_frames += led.mode() == LedMode::kScanning;
  });
  ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(scanning_frames, frames);
  EXPECT_GT(frames, 0);
  EXPECT_EQ(led.mode(), LedMode::kIdle);
  EXPECT_TRUE(rig.world->LineAsserted("led"));

  r = seq.Run("no-such-profile");
  ASSERT_EQ(r.state, ScanState::kFault);
  EXPECT_EQ(led.mode(), LedMode::kFault);
  EXPECT_NEAR(Watch(rig, led, 2 * kNsPerSec).rising, 4, 1);
}

}  // namespace
}  // namespace er
