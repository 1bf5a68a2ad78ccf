#include "firmware/sequencer.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/crc32c.h"
#include "common/range_scan.h"
#include "hal/sim/sim_camera.h"
#include "test_rig.h"

namespace er {
namespace {

using test::SimRig;

double AngleDiff(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180) d -= 360;
  if (d < -180) d += 360;
  return std::abs(d);
}

// The whole spool of one session, decoded, in order.
std::vector<Message> Spooled(Spool& spool) {
  std::vector<Message> out;
  for (const SpoolEntry& e : spool.Pending()) {
    std::vector<std::uint8_t> bytes;
    Message m;
    Status s = spool.Read(e, bytes, &m);
    EXPECT_TRUE(s.ok()) << s.ToString();
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<FrameTag> Frames(const std::vector<Message>& msgs, Pass pass) {
  std::vector<FrameTag> out;
  for (const Message& m : msgs) {
    if (m.type != MessageType::kFrame) continue;
    FrameTag t;
    EXPECT_TRUE(FrameTag::FromJson(m.tag, t).ok());
    if (t.pass == pass) out.push_back(t);
  }
  return out;
}

const Message* Attachment(const std::vector<Message>& msgs, const std::string& name) {
  for (const Message& m : msgs)
    if (m.type == MessageType::kAttachment && m.tag.value("name", "") == name) return &m;
  return nullptr;
}

nlohmann::json Json(const Message& m) {
  return nlohmann::json::parse(m.payload.begin(), m.payload.end());
}

// The truth entry recorded at exactly this capture time.
const nlohmann::json* TruthAt(const nlohmann::json& list, std::int64_t capture_ns) {
  for (const auto& e : list)
    if (e["capture_ns"].get<std::int64_t>() == capture_ns) return &e;
  return nullptr;
}

void ExpectSafe(SimRig& rig) {
  EXPECT_FALSE(rig.world->LineAsserted(rig.config.turntable.enable_line)) << "motor still enabled";
  for (const LightConfig& l : rig.config.lights) {
    EXPECT_FALSE(rig.world->LightOn(l.id)) << "light " << l.id << " still on";
    EXPECT_FALSE(rig.devices.lights.at(l.id)->IsOn());
  }
  EXPECT_FALSE(rig.world->AnyLaserOn());
}

TEST(Sequencer, SmallScanSpoolsStartFramesAttachmentsEndWithTrueAngles) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  int notified = 0;
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, [&] { ++notified; }, abort);
  const ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.ExitCode(), 0);
  EXPECT_EQ(seq.state(), ScanState::kDone);
  EXPECT_EQ(r.frames.range, 3);
  EXPECT_EQ(r.frames.colour, 6);

  const std::vector<Message> msgs = Spooled(*rig.spool);
  ASSERT_GE(msgs.size(), 1u + 9 + 1 + 1);
  EXPECT_EQ(notified, static_cast<int>(msgs.size()));
  EXPECT_EQ(r.messages, msgs.size());
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    EXPECT_EQ(msgs[i].seq(), i);
    EXPECT_EQ(msgs[i].session_id(), r.session_id);
  }
  // start, 9 frames, the attachments, end: in that order.
  EXPECT_EQ(msgs.front().type, MessageType::kSessionStart);
  EXPECT_EQ(msgs.front().tag["profile"], "default");
  for (std::size_t i = 1; i <= 9; ++i) EXPECT_EQ(msgs[i].type, MessageType::kFrame) << i;
  for (std::size_t i = 10; i + 1 < msgs.size(); ++i)
    EXPECT_EQ(msgs[i].type, MessageType::kAttachment) << i;
  const Message& end = msgs.back();
  ASSERT_EQ(end.type, MessageType::kSessionEnd);
  EXPECT_EQ(end.tag["status"], "complete");
  EXPECT_EQ(end.tag["frames"]["range"], 3);
  EXPECT_EQ(end.tag["frames"]["colour"], 6);
  EXPECT_EQ(end.tag["messages"], msgs.size());

  const Message* cam_truth = Attachment(msgs, "ground_truth/camera_truth.json");
  const Message* scan_truth = Attachment(msgs, "ground_truth/scanner_truth.json");
  ASSERT_TRUE(cam_truth && scan_truth);
  const nlohmann::json cam_frames = Json(*cam_truth)["frames"];
  const nlohmann::json scans = Json(*scan_truth)["scans"];

  const auto range = Frames(msgs, Pass::kRange);
  ASSERT_EQ(range.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const FrameTag& t = range[i];
    EXPECT_EQ(t.step_index, i);
    EXPECT_DOUBLE_EQ(t.commanded_angle_deg, 120.0 * i);
    EXPECT_LT(AngleDiff(t.measured_angle_deg, t.commanded_angle_deg), 0.05);
    EXPECT_TRUE(t.laser_on);
    EXPECT_EQ(t.laser, "laser_left") << "the sim scanner scans with the first laser";
    EXPECT_EQ(t.light_id, -1);
    EXPECT_EQ(t.pixel_format, "PLY");
    EXPECT_EQ(t.width, 40);
    EXPECT_EQ(t.height, 30);
    EXPECT_GE(t.capture_ns, t.settled_ns);
    const nlohmann::json* truth = TruthAt(scans, t.capture_ns);
    ASSERT_TRUE(truth) << "no scanner truth at " << t.capture_ns;
    EXPECT_LT(AngleDiff((*truth)["table_angle_deg"].get<double>(), t.commanded_angle_deg), 0.05);
  }
  const auto colour = Frames(msgs, Pass::kColour);
  ASSERT_EQ(colour.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    const FrameTag& t = colour[i];
    EXPECT_EQ(t.step_index, i);
    EXPECT_DOUBLE_EQ(t.commanded_angle_deg, 60.0 * i);
    EXPECT_LT(AngleDiff(t.measured_angle_deg, t.commanded_angle_deg), 0.05);
    EXPECT_FALSE(t.laser_on);
    EXPECT_EQ(t.light_id, 0);
    EXPECT_EQ(t.device, "sim-camera");
    EXPECT_EQ(t.pixel_format, "RGB24");
    EXPECT_EQ(t.width, 160);
    EXPECT_EQ(t.height, 120);
    EXPECT_DOUBLE_EQ(t.exposure_us, rig.config.camera.exposure_us);
    EXPECT_GE(t.capture_ns, t.settled_ns) << "a frame exposed before the table settled";
    const nlohmann::json* truth = TruthAt(cam_frames, t.capture_ns);
    ASSERT_TRUE(truth) << "no camera truth at " << t.capture_ns;
    EXPECT_LT(AngleDiff((*truth)["table_angle_deg"].get<double>(), t.commanded_angle_deg), 0.05);
    EXPECT_EQ((*truth)["lights_on"], nlohmann::json::array({0}));
  }
  // Payloads: what the tags say they are.
  for (const Message& m : msgs) {
    if (m.type != MessageType::kFrame) continue;
    FrameTag t;
    ASSERT_TRUE(FrameTag::FromJson(m.tag, t).ok());
    EXPECT_EQ(t.payload_crc32c, Crc32c(0, m.payload.data(), m.payload.size()));
    if (t.pass == Pass::kColour) {
      EXPECT_EQ(m.payload.size(), 160u * 120u * 3u);
    } else {
      RangeScan scan;
      ASSERT_TRUE(ParseRangeScanPly(m.payload, "frame", scan).ok());
      EXPECT_EQ(scan.rows, 30);
      EXPECT_EQ(scan.cols, 40);
      EXPECT_GT(scan.ValidCount(), 0u) << "the object should be in view";
    }
  }
  ExpectSafe(rig);
}

TEST(Sequencer, OneRunPerLightWithTheOthersOff) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  const ScanResult r = seq.Run("two-lights");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  const std::vector<Message> msgs = Spooled(*rig.spool);
  const auto colour = Frames(msgs, Pass::kColour);
  ASSERT_EQ(colour.size(), 4u);
  const Message* cam_truth = Attachment(msgs, "ground_truth/camera_truth.json");
  ASSERT_TRUE(cam_truth);
  const nlohmann::json cam_frames = Json(*cam_truth)["frames"];
  const int want_light[] = {1, 1, 0, 0};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(colour[i].light_id, want_light[i]);
    EXPECT_EQ(colour[i].step_index, i % 2);
    EXPECT_DOUBLE_EQ(colour[i].commanded_angle_deg, 15.0 + 30.0 * (i % 2));
    const nlohmann::json* truth = TruthAt(cam_frames, colour[i].capture_ns);
    ASSERT_TRUE(truth);
    EXPECT_EQ((*truth)["lights_on"], nlohmann::json::array({want_light[i]}));
  }
  ExpectSafe(rig);
}

TEST(Sequencer, AbortMidScanKeepsThePartialCaptureAndLeavesTheRigSafe) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  seq.SetFrameObserver([&](const FrameTag& t) {
    if (t.step_index == 3) abort = true;  // as a long press or SIGTERM would
  });
  const ScanResult r = seq.Run("long");
  EXPECT_EQ(r.state, ScanState::kAborted) << r.reason;
  EXPECT_EQ(r.ExitCode(), 3);
  EXPECT_EQ(seq.state(), ScanState::kAborted);
  EXPECT_EQ(r.frames.colour, 4);
  const std::vector<Message> msgs = Spooled(*rig.spool);
  EXPECT_EQ(Frames(msgs, Pass::kColour).size(), 4u) << "the partial capture is kept";
  ASSERT_FALSE(msgs.empty());
  EXPECT_EQ(msgs.back().type, MessageType::kSessionEnd);
  EXPECT_EQ(msgs.back().tag["status"], "aborted");
  EXPECT_EQ(msgs.back().tag["frames"]["colour"], 4);
  EXPECT_TRUE(Attachment(msgs, "ground_truth/camera_truth.json"));
  // No step after the abort: the table is still at the last stop.
  EXPECT_LT(AngleDiff(rig.devices.turntable->MeasuredAngle(), 27.0), 0.05);
  ExpectSafe(rig);
}

TEST(Sequencer, CameraTimeoutsRestartTheStream) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  auto* cam = dynamic_cast<hal::sim::SimCamera*>(rig.devices.camera.get());
  ASSERT_TRUE(cam);
  cam->InjectTimeouts(2);
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  const ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.camera_restarts, 2);
  EXPECT_EQ(r.frames.colour, 6);
  for (const FrameTag& t : Frames(Spooled(*rig.spool), Pass::kColour))
    EXPECT_GE(t.capture_ns, t.settled_ns);
}

TEST(Sequencer, ACameraThatNeverAnswersFaultsTheScan) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  auto* cam = dynamic_cast<hal::sim::SimCamera*>(rig.devices.camera.get());
  ASSERT_TRUE(cam);
  cam->InjectTimeouts(1000);
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  const ScanResult r = seq.Run("default");
  EXPECT_EQ(r.state, ScanState::kFault);
  EXPECT_EQ(r.ExitCode(), 1);
  EXPECT_NE(r.reason.find("camera"), std::string::npos) << r.reason;
  EXPECT_EQ(r.frames.range, 3);
  const std::vector<Message> msgs = Spooled(*rig.spool);
  ASSERT_FALSE(msgs.empty());
  EXPECT_EQ(msgs.back().tag["status"], "fault");
  ExpectSafe(rig);
}

TEST(Sequencer, AFullSpoolFaultsTheScanInsteadOfLosingFrames) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  SpoolOptions o;
  o.dir = rig.tmp.path() + "/full-spool";
  o.min_free_bytes = 1ull << 62;
  std::unique_ptr<Spool> full;
  ASSERT_TRUE(Spool::Open(o, full).ok());
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *full, {}, abort);
  const ScanResult r = seq.Run("default");
  EXPECT_EQ(r.state, ScanState::kFault);
  EXPECT_EQ(r.ExitCode(), 1);
  EXPECT_NE(r.reason.find("disk full"), std::string::npos) << r.reason;
  EXPECT_EQ(full->PendingCount(), 0u);
  ExpectSafe(rig);
}

// A camera whose every `period`-th frame was exposed a second too early (a frame queued in the
// driver before the table settled); period 1 = every frame.
class StaleCamera final : public hal::Camera {
 public:
  StaleCamera(std::unique_ptr<hal::Camera> inner, int period)
      : inner_(std::move(inner)), period_(period) {}
  std::string Name() const override { return inner_->Name(); }
  std::vector<hal::Attachment> Attachments() override { return inner_->Attachments(); }
  Status Configure(const hal::CameraSettings& s) override { return inner_->Configure(s); }
  Status Start() override { return inner_->Start(); }
  Status Stop() override { return inner_->Stop(); }
  Status Capture(hal::CameraFrame& out, Nanos timeout) override {
    ER_RETURN_IF_ERROR(inner_->Capture(out, timeout));
    if (++n_ % period_ == 0 || period_ == 1) out.exposure_start_ns -= kNsPerSec;
    return Status::Ok();
  }

 private:
  std::unique_ptr<hal::Camera> inner_;
  int period_;
  int n_ = 0;
};

TEST(Sequencer, FramesExposedBeforeTheTableSettledAreDiscardedAndRetaken) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  rig.devices.camera = std::make_unique<StaleCamera>(std::move(rig.devices.camera), 2);
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  const ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.frames.colour, 6);
  EXPECT_GE(r.discarded_frames, 5);  // every second capture is stale
  for (const FrameTag& t : Frames(Spooled(*rig.spool), Pass::kColour))
    EXPECT_GE(t.capture_ns, t.settled_ns);
}

TEST(Sequencer, ACameraThatOnlyDeliversStaleFramesFaults) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  rig.devices.camera = std::make_unique<StaleCamera>(std::move(rig.devices.camera), 1);
  std::atomic<bool> abort{false};
  SequencerOptions o;
  o.max_stale_frames = 3;
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort, o);
  const ScanResult r = seq.Run("default");
  EXPECT_EQ(r.state, ScanState::kFault);
  EXPECT_EQ(r.discarded_frames, 4);
  EXPECT_EQ(r.frames.colour, 0);
  ExpectSafe(rig);
}

// A camera with `queued` buffers that were all filled while the table moved: each fresh frame
// comes after that many stale ones.
class QueuedStaleCamera final : public hal::Camera {
 public:
  QueuedStaleCamera(std::unique_ptr<hal::Camera> inner, int queued)
      : inner_(std::move(inner)), queued_(queued) {}
  std::string Name() const override { return inner_->Name(); }
  std::vector<hal::Attachment> Attachments() override { return inner_->Attachments(); }
  Status Configure(const hal::CameraSettings& s) override { return inner_->Configure(s); }
  Status Start() override { return inner_->Start(); }
  Status Stop() override { return inner_->Stop(); }
  Status Capture(hal::CameraFrame& out, Nanos timeout) override {
    ER_RETURN_IF_ERROR(inner_->Capture(out, timeout));
    if (n_++ % (queued_ + 1) < queued_) out.exposure_start_ns -= kNsPerSec;
    return Status::Ok();
  }

 private:
  std::unique_ptr<hal::Camera> inner_;
  int queued_;
  int n_ = 0;
};

TEST(Sequencer, TheStaleFrameLimitFollowsTheCamerasBuffers) {
  SimRig rig;
  nlohmann::json j = test::SmallSimConfigJson(rig.tmp.path() + "/spool");
  j["camera"]["buffers"] = 24;
  rig.Open(j);
  if (HasFatalFailure()) return;
  rig.devices.camera = std::make_unique<QueuedStaleCamera>(std::move(rig.devices.camera), 24);
  std::atomic<bool> abort{false};
  const SequencerOptions o = SequencerOptions::FromConfig(rig.config);
  EXPECT_GE(o.max_stale_frames, 25);
  EXPECT_EQ(SequencerOptions::FromConfig(RigConfig{}).max_stale_frames, 16);  // 4 buffers
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort, o);
  const ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(r.frames.colour, 6);
  EXPECT_EQ(r.discarded_frames, 6 * 24);
}

TEST(Sequencer, TableWithoutHomeSensorStillScansAndReportsItsStates) {
  SimRig rig;
  nlohmann::json j = test::SmallSimConfigJson(rig.tmp.path() + "/spool");
  j["turntable"].erase("index_line");
  rig.Open(j);
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  std::vector<ScanState> states;
  seq.SetStateObserver([&](ScanState s) { states.push_back(s); });
  int capturing_at_frame = 0;
  seq.SetFrameObserver([&](const FrameTag&) {
    capturing_at_frame += !states.empty() && states.back() == ScanState::kCapturing;
  });
  const ScanResult r = seq.Run("default");
  ASSERT_EQ(r.state, ScanState::kDone) << r.reason;
  EXPECT_EQ(capturing_at_frame, 9) << "every frame is spooled in the capturing state";
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.front(), ScanState::kHoming);
  EXPECT_EQ(states.back(), ScanState::kDone);
  EXPECT_EQ(r.missed_steps, 0);
  for (const FrameTag& t : Frames(Spooled(*rig.spool), Pass::kColour))
    EXPECT_LT(AngleDiff(t.measured_angle_deg, t.commanded_angle_deg), 0.05);
}

TEST(Sequencer, UnknownProfileIsAFaultBeforeAnythingMoves) {
  SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  const ScanResult r = seq.Run("nope");
  EXPECT_EQ(r.state, ScanState::kFault);
  EXPECT_NE(r.reason.find("nope"), std::string::npos);
  EXPECT_EQ(rig.spool->PendingCount(), 0u);
}

}  // namespace
}  // namespace er
