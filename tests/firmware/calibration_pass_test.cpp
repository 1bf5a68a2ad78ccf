// The calibration pass with board tilts on the simulated rig: before each tilt the button's LED
// comes on and the simulated person props the board and presses; each stop gives one frame with
// the lasers off and one per laser, tagged with the laser and the tilt. With more than one light,
// each tilt's stops run once per light, the lasers' frames only under the first.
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

TEST(CalibrationPass, EveryLightImagesTheBoardTheLasersOnlyUnderTheFirst) {
  SimRig rig;
  nlohmann::json j = test::SmallSimConfigJson(rig.tmp.path() + "/spool");
  j["profiles"]["calibrate"] = {
      {"passes", {{{"pass", "calibration"}, {"count", 2}, {"step_deg", 10.0}, {"start_deg", 0.0},
                   {"lights", {1, 0}}, {"board_tilts", 2}}}}};
  rig.Open(j);
  if (HasFatalFailure()) return;
  std::vector<FrameTag> tags;
  std::vector<std::pair<bool, bool>> lit;  // lights 0 and 1 on while each frame was handed over
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, [] {}, abort);
  seq.SetFrameObserver([&](const FrameTag& t) {
    tags.push_back(t);
    lit.emplace_back(rig.world->LightOn(0), rig.world->LightOn(1));
  });
  const ScanResult r = seq.Run("calibrate");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  // Per tilt: light 1 (the first) with both lasers at 2 stops (6 frames), then light 0 with the
  // lasers off only (2 frames).
  ASSERT_EQ(tags.size(), 16u);
  EXPECT_EQ(r.frames.calibration, 16);
  const std::vector<std::string> lasers{"", "laser_left", "laser_right"};
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const FrameTag& t = tags[i];
    const std::size_t k = i % 8;  // within the tilt
    EXPECT_EQ(t.pass, Pass::kCalibration);
    EXPECT_EQ(t.board_tilt, static_cast<int>(i / 8));
    if (k < 6) {
      EXPECT_EQ(t.light_id, 1) << i;
      EXPECT_EQ(t.step_index, static_cast<int>(k / 3)) << i;
      EXPECT_EQ(t.laser, lasers[k % 3]) << i;
    } else {
      EXPECT_EQ(t.light_id, 0) << i;
      EXPECT_EQ(t.step_index, static_cast<int>(k - 6)) << i;
      EXPECT_TRUE(t.laser.empty()) << i;
      EXPECT_FALSE(t.laser_on) << i;
    }
    EXPECT_EQ(lit[i].first, t.light_id == 0) << i;
    EXPECT_EQ(lit[i].second, t.light_id == 1) << i;
  }
  EXPECT_FALSE(rig.world->AnyLaserOn());
}

}  // namespace
}  // namespace er
