// The range pass with the line-laser scanner on the simulated rig: one profile per laser per
// stop, named in the tag, and a laser that lights nothing faults the pass naming its line.
#include <gtest/gtest.h>

#include "common/range_scan.h"
#include "firmware/sequencer.h"
#include "test_rig.h"

namespace er {
namespace {

using test::SimRig;

nlohmann::json LineLaserJson(const std::string& spool_dir) {
  nlohmann::json j = test::SmallSimConfigJson(spool_dir);
  j["range_scanner"]["backend"] = "line-laser";
  return j;
}

std::vector<FrameTag> RangeTags(Spool& spool) {
  std::vector<FrameTag> out;
  for (const SpoolEntry& e : spool.Pending()) {
    std::vector<std::uint8_t> bytes;
    Message m;
    EXPECT_TRUE(spool.Read(e, bytes, &m).ok());
    FrameTag t;
    if (m.type == MessageType::kFrame && FrameTag::FromJson(m.tag, t).ok() && t.pass == Pass::kRange)
      out.push_back(t);
  }
  return out;
}

TEST(LineLaserPass, OneProfilePerLaserPerStopNamedInTheTag) {
  SimRig rig;
  rig.Open(LineLaserJson(rig.tmp.path() + "/spool"));
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, [] {}, abort);
  const ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.frames.range, 6);
  const std::vector<FrameTag> tags = RangeTags(*rig.spool);
  ASSERT_EQ(tags.size(), 6u);
  for (std::size_t i = 0; i < tags.size(); ++i) {
    EXPECT_EQ(tags[i].step_index, static_cast<int>(i / 2));
    EXPECT_EQ(tags[i].laser, i % 2 ? "laser_right" : "laser_left");
    EXPECT_TRUE(tags[i].laser_on);
    EXPECT_EQ(tags[i].device, "line-laser");
    EXPECT_EQ(tags[i].width, rig.config.range_scanner.peaks_per_line) << "a profile: an entry per image row and peak";
    EXPECT_EQ(tags[i].height, 120);
  }
  EXPECT_FALSE(rig.world->AnyLaserOn());
}

TEST(LineLaserPass, ALaserWiredToAnotherLineFaultsThePassNamingIt) {
  SimRig rig;
  nlohmann::json j = LineLaserJson(rig.tmp.path() + "/spool");
  // The right laser is really on a spare line: switching laser_right lights nothing.
  j["lines"]["laser_spare"] = {{"backend", "sim"}, {"chip", "sim0"}, {"offset", 10}, {"direction", "output"}};
  j["sim"]["lasers"][1]["line"] = "laser_spare";
  rig.Open(j);
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, [] {}, abort);
  const ScanResult r = seq.Run("default");
  EXPECT_EQ(r.state, ScanState::kFault);
  EXPECT_NE(r.reason.find("laser laser_right lit nothing at 2 of 3 stops"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("$.lines.laser_right"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("$.calibration.lasers"), std::string::npos) << r.reason;
  // The left laser's profiles of the stops before the fault were kept.
  const std::vector<FrameTag> tags = RangeTags(*rig.spool);
  ASSERT_EQ(tags.size(), 4u);
  EXPECT_EQ(tags[0].laser, "laser_left");
  EXPECT_FALSE(rig.world->AnyLaserOn());
}

}  // namespace
}  // namespace er
