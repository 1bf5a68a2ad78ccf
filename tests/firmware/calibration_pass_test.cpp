// The calibration pass with board tilts on the simulated rig: before each tilt the button's LED
// comes on and the simulated person props the board and presses; each stop gives one frame with
// the lasers off and one per laser, tagged with the laser and the tilt.
#include <gtest/gtest.h>

#include "firmware/sequencer.h"
#include "test_rig.h"

namespace er {
namespace {

using test::SimRig;

TEST(CalibrationPass, OneRunPerTiltAfterThePersonPressesWithEachLaserFrame) {
  SimRig rig;
  nlohmann::json j = test::SmallSimConfigJson(rig.tmp.path() + "/spool");
  j["profiles"]["calibrate"] = {
      {"passes", {{{"pass", "calibration"}, {"count", 3}, {"step_deg", 10.0}, {"start_deg", -10.0},
                   {"lights", {0}}, {"board_tilts", 2}}}}};
  rig.Open(j);
  if (HasFatalFailure()) return;
  ASSERT_EQ(rig.world->board_tilt.load(), -1) << "no board before the rig asks for it";
  std::vector<std::pair<Nanos, bool>> led;
  const int led_offset = rig.config.lines.at(rig.config.button.led_line).offset;
  rig.world->chip.Listen(led_offset, [&](bool v, Nanos t) { led.emplace_back(t, v); });
  std::vector<FrameTag> tags;
  std::vector<int> tilt_seen;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, [] {}, abort);
  seq.SetFrameObserver([&](const FrameTag& t) {
    tags.push_back(t);
    tilt_seen.push_back(rig.world->board_tilt.load());
  });
  const ScanResult r = seq.Run("calibrate");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.frames.calibration, 2 * 3 * 3);
  ASSERT_EQ(tags.size(), 18u);
  const std::vector<std::string> lasers{"", "laser_left", "laser_right"};
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const FrameTag& t = tags[i];
    EXPECT_EQ(t.pass, Pass::kCalibration);
    EXPECT_EQ(t.board_tilt, static_cast<int>(i / 9));
    EXPECT_EQ(tilt_seen[i], t.board_tilt) << "the board stood at the tagged tilt";
    EXPECT_EQ(t.step_index, static_cast<int>(i % 9 / 3));
    EXPECT_EQ(t.laser, lasers[i % 3]);
    EXPECT_EQ(t.laser_on, !lasers[i % 3].empty());
    EXPECT_EQ(t.light_id, 0);
  }
  // The LED came on twice (once per tilt) and went off before the tilt's first frame.
  ASSERT_EQ(led.size(), 4u);
  EXPECT_TRUE(led[0].second);
  EXPECT_FALSE(led[1].second);
  EXPECT_LT(led[1].first, tags[0].capture_ns);
  EXPECT_GT(led[2].first, tags[8].capture_ns);
  EXPECT_LT(led[3].first, tags[9].capture_ns);
  EXPECT_FALSE(rig.world->AnyLaserOn());
}

}  // namespace
}  // namespace er
