// Calibration passes of the white card and of the empty table: the person sets up what the pass
// names (sim.person) after the button's LED asks, once per pass; a white-card pass takes its
// count at each exposure of its bracket at one stop, a backdrop pass runs its stops per light.
#include <gtest/gtest.h>

#include "firmware/sequencer.h"
#include "test_rig.h"

namespace er {
namespace {

using test::SimRig;

TEST(WhiteCardPass, BracketsTheExposureThenTheBoardThenTheEmptyTable) {
  SimRig rig;
  nlohmann::json j = test::SmallSimConfigJson(rig.tmp.path() + "/spool");
  j["sim"]["person"] = {"white-card", "board", "backdrop"};
  j["profiles"]["calibrate"] = {
      {"passes",
       {{{"pass", "calibration"}, {"subject", "white-card"}, {"count", 2}, {"step_deg", 0.0}, {"start_deg", 30.0},
         {"lights", {0}}, {"exposures", {0.25, 1.0, 2.0}}},
        {{"pass", "calibration"}, {"count", 2}, {"step_deg", 10.0}, {"lights", {0}}, {"board_tilts", 1}},
        {{"pass", "calibration"}, {"subject", "backdrop"}, {"count", 3}, {"step_deg", 10.0}, {"lights", {0, 1}}}}}};
  rig.Open(j);
  if (HasFatalFailure()) return;
  std::vector<FrameTag> tags;
  std::vector<Subject> seen;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, [] {}, abort);
  seq.SetFrameObserver([&](const FrameTag& t) {
    tags.push_back(t);
    seen.push_back(rig.world->setup.load());
  });
  const ScanResult r = seq.Run("calibrate");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  // 3 exposures x 2 frames; 2 stops x (off + 2 lasers); 3 stops x 2 lights.
  ASSERT_EQ(tags.size(), 6u + 6u + 6u);
  EXPECT_EQ(r.frames.calibration, 18);
  const double nominal = rig.config.camera.exposure_us;
  const std::vector<double> bracket{0.25, 1.0, 2.0};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(tags[i].subject, Subject::kWhiteCard) << i;
    EXPECT_EQ(seen[i], Subject::kWhiteCard) << i;
    EXPECT_NEAR(tags[i].exposure_us, nominal * bracket[i / 2], 1e-9) << i;
    EXPECT_EQ(tags[i].step_index, static_cast<int>(i)) << i;
    EXPECT_DOUBLE_EQ(tags[i].commanded_angle_deg, 30.0);
    EXPECT_FALSE(tags[i].laser_on);
  }
  for (std::size_t i = 6; i < 12; ++i) {
    EXPECT_EQ(tags[i].subject, Subject::kBoard) << i;
    EXPECT_EQ(seen[i], Subject::kBoard) << i;
    EXPECT_EQ(tags[i].board_tilt, 0) << i;
    EXPECT_NEAR(tags[i].exposure_us, nominal, 1e-9) << "the board pass is back at the nominal exposure";
  }
  for (std::size_t i = 12; i < 18; ++i) {
    EXPECT_EQ(tags[i].subject, Subject::kBackdrop) << i;
    EXPECT_EQ(seen[i], Subject::kBackdrop) << i;
    EXPECT_EQ(tags[i].light_id, i < 15 ? 0 : 1) << i;
    EXPECT_EQ(tags[i].board_tilt, -1) << i;
    EXPECT_FALSE(tags[i].laser_on) << "no laser frames off the board";
  }
}

TEST(WhiteCardPass, RigConfigRefusesABracketOutsideAWhiteCardPass) {
  SimRig rig;
  nlohmann::json j = test::SmallSimConfigJson(rig.tmp.path() + "/spool");
  j["profiles"]["calibrate"] = {
      {"passes", {{{"pass", "calibration"}, {"count", 2}, {"step_deg", 10.0}, {"exposures", {0.5, 1.0}}}}}};
  RigConfig c;
  const Status s = ParseRigConfig(j, c, "test.json");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("$.profiles.calibrate.passes[0].exposures"), std::string::npos) << s.message();
  j["profiles"]["calibrate"]["passes"][0] = {{"pass", "calibration"}, {"subject", "backdrop"}, {"count", 2},
                                             {"step_deg", 10.0}, {"board_tilts", 2}};
  const Status t = ParseRigConfig(j, c, "test.json");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.message().find("board_tilts"), std::string::npos) << t.message();
}

}  // namespace
}  // namespace er
