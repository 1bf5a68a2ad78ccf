#include "hal/sim/sim_gpio.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace er::hal::sim {
namespace {

TEST(SimGpio, OutputListenersSeePhysicalLevelAndClockTime) {
  VirtualClock clock;
  SimGpioChip chip("sim0", clock);
  std::vector<std::pair<bool, Nanos>> seen;
  chip.Listen(2, [&](bool v, Nanos t) { seen.emplace_back(v, t); });
  auto plain = chip.OpenOutput(1, "plain");
  auto inverted = chip.OpenOutput(2, "enable", /*active_low=*/true);
  ASSERT_TRUE(plain->Set(true).ok());
  EXPECT_TRUE(chip.OutputValue(1));
  const Nanos t0 = clock.Now();
  ASSERT_TRUE(inverted->Set(true).ok());  // asserted = physical low
  clock.Advance(Ms(5));
  ASSERT_TRUE(inverted->Set(false).ok());
  EXPECT_TRUE(chip.OutputValue(2));
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_FALSE(seen[0].first);
  EXPECT_EQ(seen[0].second, t0);
  EXPECT_TRUE(seen[1].first);
  EXPECT_EQ(seen[1].second, t0 + Ms(5));
  EXPECT_EQ(inverted->Name(), "enable");
}

TEST(SimGpio, ActiveLowInputReadsAndEdgesAreLogical) {
  VirtualClock clock;
  SimGpioChip chip("sim0", clock);
  chip.InitInput(7, true);  // pulled up: released
  auto button = chip.OpenInput(7, "button", /*active_low=*/true);
  bool v = true;
  ASSERT_TRUE(button->Read(v).ok());
  EXPECT_FALSE(v);
  Edge e;
  EXPECT_EQ(button->WaitEdge(0, e).code(), Code::kTimeout);  // InitInput queues no edge
  chip.DriveInput(7, false, clock.Now());                    // pressed
  ASSERT_TRUE(button->Read(v).ok());
  EXPECT_TRUE(v);
  ASSERT_TRUE(button->WaitEdge(Ms(10), e).ok());
  EXPECT_TRUE(e.rising);
  chip.DriveInput(7, false, clock.Now());  // no change, no edge
  EXPECT_EQ(button->WaitEdge(0, e).code(), Code::kTimeout);
}

TEST(SimGpio, VirtualWaitJumpsToQueuedEdgeOrTimesOut) {
  VirtualClock clock;
  SimGpioChip chip("sim0", clock);
  auto in = chip.OpenInput(3, "index");
  const Nanos t0 = clock.Now();
  chip.DriveInput(3, true, t0 + Ms(40));
  bool v = true;
  ASSERT_TRUE(in->Read(v).ok());
  EXPECT_FALSE(v);  // not yet: the change lies in the future

  Edge e;
  // Due after the timeout: time out, advance by exactly the timeout, keep the edge.
  EXPECT_EQ(in->WaitEdge(Ms(25), e).code(), Code::kTimeout);
  EXPECT_EQ(clock.Now(), t0 + Ms(25));
  ASSERT_TRUE(in->WaitEdge(Ms(100), e).ok());
  EXPECT_TRUE(e.rising);
  EXPECT_EQ(e.timestamp, t0 + Ms(40));
  EXPECT_EQ(clock.Now(), t0 + Ms(40));
  ASSERT_TRUE(in->Read(v).ok());
  EXPECT_TRUE(v);

  EXPECT_EQ(in->WaitEdge(Ms(50), e).code(), Code::kTimeout);
  EXPECT_EQ(clock.Now(), t0 + Ms(90));
}

TEST(SimGpio, EdgesQueuedOutOfOrderComeOutInTimeOrder) {
  VirtualClock clock;
  SimGpioChip chip("sim0", clock);
  auto in = chip.OpenInput(4, "in");
  const Nanos t0 = clock.Now();
  chip.DriveInput(4, true, t0 + Ms(10));
  chip.DriveInput(4, false, t0 + Ms(30));
  chip.DriveInput(4, true, t0 + Ms(50));
  Edge e;
  std::vector<Nanos> times;
  while (in->WaitEdge(Ms(100), e).ok()) times.push_back(e.timestamp - t0);
  EXPECT_EQ(times, (std::vector<Nanos>{Ms(10), Ms(30), Ms(50)}));
}

TEST(SimGpio, RealClockWaitWakesOnEdgeFromAnotherThread) {
  RealClock clock;
  SimGpioChip chip("sim0", clock);
  auto in = chip.OpenInput(0, "in");
  Edge e;
  const Nanos t0 = clock.Now();
  EXPECT_EQ(in->WaitEdge(Ms(30), e).code(), Code::kTimeout);
  EXPECT_GE(clock.Now() - t0, Ms(30));

  std::thread driver([&] {
    clock.SleepFor(Ms(20));
    chip.DriveInput(0, true, clock.Now());
  });
  const Nanos t1 = clock.Now();
  Status s = in->WaitEdge(Ms(2000), e);
  const Nanos waited = clock.Now() - t1;
  driver.join();
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_TRUE(e.rising);
  EXPECT_LT(waited, Ms(1000));
}

}  // namespace
}  // namespace er::hal::sim
