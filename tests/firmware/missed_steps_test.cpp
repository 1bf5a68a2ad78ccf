// The once-per-revolution check through the whole sequencer: a simulated table that loses steps
// (sim.miss_step_every) on the virtual clock. Each stop of the profile is a full revolution past
// the index, so the check runs before every frame: every frame's tagged angle matches the true
// table angle the camera saw, and the session reports the lost steps. The colour stops are all
// approached upwards, so the simulated backlash (sim.backlash_deg) does not enter the angles.
#include <cmath>

#include <gtest/gtest.h>

#include "firmware/sequencer.h"
#include "test_rig.h"

namespace er {
namespace {

double AngleDiff(double a, double b) { return std::fabs(std::remainder(a - b, 360.0)); }

std::vector<Message> Spooled(Spool& spool) {
  std::vector<Message> out;
  for (const SpoolEntry& e : spool.Pending()) {
    std::vector<std::uint8_t> bytes;
    Message m;
    EXPECT_TRUE(spool.Read(e, bytes, &m).ok());
    out.push_back(std::move(m));
  }
  return out;
}

nlohmann::json Attachment(const std::vector<Message>& msgs, const std::string& name) {
  for (const Message& m : msgs)
    if (m.type == MessageType::kAttachment && m.tag.value("name", "") == name)
      return nlohmann::json::parse(m.payload.begin(), m.payload.end());
  return {};
}

// The range move down to -340 deg loses steps after its only index crossing; the move back up
// loses as many before it, so the two cancel at that crossing. The stepper therefore checks at
// the index before reversing after a long unchecked run (StepperTurntable::kReversalCheckDeg).
TEST(MissedSteps, FoundAtTheIndexEveryRevolutionAndEveryFrameCarriesTheTrueAngle) {
  test::SimRig rig;
  nlohmann::json j = test::SmallSimConfigJson(rig.tmp.path() + "/spool");
  j["sim"]["miss_step_every"] = 700;
  // The drive's once-per-turn run-out (if the sim has one) is an angle error no step count can
  // see; it is calibration's business, not this test's.
  if (j["sim"].contains("eccentricity_deg")) j["sim"]["eccentricity_deg"] = 0.0;
  j["profiles"]["spin"] = {
      {"passes",
       {{{"pass", "range"}, {"count", 2}, {"step_deg", 360.0}, {"start_deg", -340.0}},
        {{"pass", "colour"}, {"count", 4}, {"step_deg", 360.0}, {"start_deg", 30.0},
         {"lights", {0}}}}}};
  rig.Open(j);
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  const ScanResult r = seq.Run("spin");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.frames.colour, 4);

  // Lost on the way: about one revolution's worth of steps per stop (12800 / 700 each); the
  // index found all but those lost in the last few degrees before each frame.
  const long long lost = rig.world->table.StepsMissed();
  ASSERT_GT(lost, 50);
  EXPECT_GT(r.missed_steps, lost * 8 / 10);
  EXPECT_LE(r.missed_steps, lost);
  EXPECT_NE(r.Summary().find(std::to_string(r.missed_steps) + " missed steps corrected"),
            std::string::npos)
      << r.Summary();

  const std::vector<Message> msgs = Spooled(*rig.spool);
  ASSERT_FALSE(msgs.empty());
  ASSERT_EQ(msgs.back().type, MessageType::kSessionEnd);
  EXPECT_EQ(msgs.back().tag.value("missed_steps", -1LL), r.missed_steps);

  const nlohmann::json truth = Attachment(msgs, "ground_truth/camera_truth.json");
  ASSERT_TRUE(truth.contains("frames"));
  const double steps_per_deg = 200 * 16 * 4.0 / 360.0;
  int checked = 0;
  for (const Message& m : msgs) {
    if (m.type != MessageType::kFrame) continue;
    FrameTag t;
    ASSERT_TRUE(FrameTag::FromJson(m.tag, t).ok());
    if (t.pass != Pass::kColour) continue;
    const nlohmann::json* e = nullptr;
    for (const auto& f : truth["frames"])
      if (f["capture_ns"].get<std::int64_t>() == t.capture_ns) e = &f;
    ASSERT_NE(e, nullptr) << "no truth for frame " << t.seq;
    // Within two microsteps (a step or so lost after the crossing) plus the settled ringing.
    EXPECT_LT(AngleDiff(t.measured_angle_deg, (*e)["table_angle_deg"].get<double>()),
              2.0 / steps_per_deg + 0.01)
        << "frame " << t.step_index;
    EXPECT_LT(AngleDiff(t.measured_angle_deg, t.commanded_angle_deg), 0.5 / steps_per_deg);
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

TEST(MissedSteps, WithoutFaultsNothingIsReported) {
  test::SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  const ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.missed_steps, 0);
}

}  // namespace
}  // namespace er
