#include "firmware/sequencer.h"

#include <algorithm>
#include <cstdio>
#include <map>

#include "common/log.h"
#include "common/range_scan.h"

namespace er {
namespace {

auto& L() {
  static auto log = Log("seq");
  return log;
}

Status AbortedStatus() { return {Code::kAborted, "abort requested"}; }

// The fields every frame of a table stop shares, whichever device captured it.
FrameTag StopTag(Pass pass, int step, double commanded_deg, double measured_deg, Nanos capture_ns,
                 Nanos settled_ns, const std::string& device) {
  FrameTag tag;
  tag.pass = pass;
  tag.step_index = step;
  tag.commanded_angle_deg = commanded_deg;
  tag.measured_angle_deg = measured_deg;
  tag.capture_ns = capture_ns;
  tag.settled_ns = settled_ns;
  tag.device = device;
  return tag;
}

// What to check when a laser lights nothing: its wiring, its calibration, the stripe detector.
std::string LaserFaultHint(const std::string& line) {
  return "check $.range_scanner.lasers, $.lines." + line +
         " (chip, offset, active_low: is this laser wired to that line?), its plane in "
         "$.calibration.lasers, $.range_scanner.peak_threshold, and on a simulated rig "
         "$.sim.lasers";
}

}  // namespace

const char* ScanStateName(ScanState s) {
  switch (s) {
    case ScanState::kIdle: return "idle";
    case ScanState::kHoming: return "homing";
    case ScanState::kMoving: return "moving";
    case ScanState::kSettling: return "settling";
    case ScanState::kCapturing: return "capturing";
    case ScanState::kWaiting: return "waiting";
    case ScanState::kDone: return "done";
    case ScanState::kAborted: return "aborted";
    case ScanState::kFault: return "fault";
  }
  return "?";
}

SequencerOptions SequencerOptions::FromConfig(const RigConfig& config) {
  SequencerOptions o;
  o.max_stale_frames = hal::StaleFrameLimit(config.camera.buffers);
  return o;
}

Status SequencerOptions::Check() const {
  if (max_stale_frames < 0) return {Code::kInvalidArgument, "max_stale_frames: expected >= 0"};
  if (max_camera_restarts < 0)
    return {Code::kInvalidArgument, "max_camera_restarts: expected >= 0"};
  return Status::Ok();
}

int ScanResult::ExitCode() const {
  switch (state) {
    case ScanState::kDone: return 0;
    case ScanState::kAborted: return 3;
    default: return 1;
  }
}

std::string ScanResult::Summary() const {
  const char* status = state == ScanState::kDone      ? "complete"
                       : state == ScanState::kAborted ? "aborted"
                                                      : "fault";
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "session %s %s: range %d, colour %d, calibration %d frames; %d stale frames "
                "discarded; %d camera restarts; %lld missed steps corrected; %llu messages "
                "spooled",
                session_id.c_str(), status, frames.range, frames.colour, frames.calibration,
                discarded_frames, camera_restarts, missed_steps,
                static_cast<unsigned long long>(messages));
  std::string s = buf;
  if (!reason.empty()) s += " (" + reason + ")";
  return s;
}

Sequencer::Sequencer(const RigConfig& config, hal::RigDevices& devices, Clock& clock,
                     Spool& spool, std::function<void()> notify, std::atomic<bool>& abort,
                     SequencerOptions options)
    : config_(config),
      dev_(devices),
      clock_(clock),
      spool_(spool),
      notify_(std::move(notify)),
      abort_(abort),
      options_(options) {}

void Sequencer::SetState(ScanState s) {
  const ScanState old = state_.exchange(s);
  if (old == s) return;
  // The per-stop states repeat hundreds of times a scan: they are debug lines.
  const bool per_stop = s == ScanState::kMoving || s == ScanState::kSettling ||
                        s == ScanState::kCapturing;
  L()->log(per_stop ? spdlog::level::debug : spdlog::level::info, "state: {} -> {}",
           ScanStateName(old), ScanStateName(s));
  if (on_state_) on_state_(s);
}

ScanResult Sequencer::Run(const std::string& profile_name) {
  ScanResult result;
  SetState(ScanState::kIdle);
  Status s = options_.Check();
  auto pit = config_.profiles.find(profile_name);
  if (s.ok() && pit == config_.profiles.end())
    s = {Code::kInvalidArgument, "profiles." + profile_name + ": no such profile"};
  if (s.ok() && (!dev_.turntable || !dev_.camera))
    s = {Code::kInvalidArgument, "the rig has no turntable or no camera"};
  if (!s.ok()) {
    SetState(ScanState::kFault);
    result.state = ScanState::kFault;
    result.reason = s.ToString();
    L()->error("scan not started: {}", result.reason);
    return result;
  }

  SessionRecorder rec(spool_, notify_);
  result.session_id = rec.session_id();
  L()->info("session {}: profile '{}', {} pass(es)", rec.session_id(), profile_name,
            pit->second.passes.size());
  const long long missed_before = dev_.turntable->MissedSteps();

  s = rec.Begin(config_, profile_name, pit->second,
                dev_.range_scanner ? dev_.range_scanner->Lasers() : std::vector<std::string>{});
  if (s.ok()) s = RunPasses(pit->second, rec, result);
  // Frames still being written count only once durable; a write that fails now faults the scan
  // like one that failed mid-pass (an abort stays an abort only if nothing was lost).
  Status fs = rec.Flush();
  if (!fs.ok() && (s.ok() || s.code() == Code::kAborted)) s = fs;

  ScanState final_state = s.ok()                        ? ScanState::kDone
                          : s.code() == Code::kAborted ? ScanState::kAborted
                                                        : ScanState::kFault;
  SafeState(final_state != ScanState::kDone);
  result.missed_steps = dev_.turntable->MissedSteps() - missed_before;
  if (result.missed_steps > 0)
    L()->warn("the table lost {} steps this scan; each was found at the index and corrected",
              result.missed_steps);
  if (!s.ok()) {
    result.reason = s.ToString();
    if (final_state == ScanState::kAborted)
      L()->warn("scan aborted: partial capture kept");
    else
      L()->error("scan fault: {}", result.reason);
  }

  // Ground truth and logs belong to a partial capture too; a spool that just failed will fail
  // again here, and then there is nothing more to record.
  if (rec.messages() > 0) {
    Status as = SpoolAttachments(rec);
    if (as.ok()) as = rec.Flush().Prefixed("attachments");
    if (!as.ok()) {
      L()->error("attachments: {}", as.ToString());
      if (final_state == ScanState::kDone) {
        final_state = ScanState::kFault;
        result.reason = as.ToString();
      }
    }
    const char* status = final_state == ScanState::kDone      ? "complete"
                         : final_state == ScanState::kAborted ? "aborted"
                                                              : "fault";
    Status es = rec.End(status, result.reason, {{"missed_steps", result.missed_steps}});
    if (!es.ok()) {
      L()->error("session end not spooled: {}", es.ToString());
      final_state = ScanState::kFault;
      if (result.reason.empty()) result.reason = es.ToString();
    }
  }
  SetState(final_state);
  result.state = final_state;
  result.frames = rec.frames();
  result.messages = rec.messages();
  return result;
}

Status Sequencer::RunPasses(const ProfileConfig& profile, SessionRecorder& rec,
                            ScanResult& result) {
  SetState(ScanState::kHoming);
  ER_RETURN_IF_ERROR(dev_.turntable->Enable(true).Prefixed("turntable enable"));
  Status hs = dev_.turntable->Home();
  if (hs.code() == Code::kUnsupported) {
    L()->info("turntable: no homing ({}); the power-on position is 0", hs.message());
  } else if (!hs.ok()) {
    return hs.Prefixed("turntable home");
  }
  if (Aborted()) return AbortedStatus();

  for (const PassConfig& pass : profile.passes) {
    Pass kind = Pass::kColour;
    if (!ParsePass(pass.pass, kind))
      return {Code::kInvalidArgument, "pass '" + pass.pass + "': unknown kind"};
    if (kind == Pass::kRange) {
      ER_RETURN_IF_ERROR(RangePass(pass, rec));
      continue;
    }
    // One run of the stops per light, in the configured order (lighting is linear: the host
    // sums them for any combination).
    // A calibration pass images the board under every light (the host fits each light's
    // position from its shading) but the lasers' stripes only under the first: the laser planes
    // do not depend on the light, so more would only lengthen the capture.
    const std::vector<int> lights = pass.lights.empty() ? std::vector<int>{-1} : pass.lights;
    const bool calibration = kind == Pass::kCalibration;
    if (calibration && pass.subject != Subject::kBoard) {
      ER_RETURN_IF_ERROR(WaitForPerson(pass.subject, -1));
      for (int light : lights)
        ER_RETURN_IF_ERROR(pass.subject == Subject::kWhiteCard
                               ? WhiteCardPass(pass, light, rec, result)
                               : CameraPass(pass, kind, light, -1, false, rec, result));
      continue;
    }
    if (pass.board_tilts == 0) {
      for (std::size_t l = 0; l < lights.size(); ++l)
        ER_RETURN_IF_ERROR(CameraPass(pass, kind, lights[l], -1, calibration && l == 0, rec, result));
      continue;
    }
    for (int tilt = 0; tilt < pass.board_tilts; ++tilt) {
      ER_RETURN_IF_ERROR(WaitForPerson(Subject::kBoard, tilt));
      for (std::size_t l = 0; l < lights.size(); ++l)
        ER_RETURN_IF_ERROR(CameraPass(pass, kind, lights[l], tilt, calibration && l == 0, rec, result));
    }
  }
  return Status::Ok();
}

Status Sequencer::MoveAndSettle(double angle_deg, Nanos& settled_ns) {
  if (Aborted()) return AbortedStatus();
  SetState(ScanState::kMoving);
  Status s = dev_.turntable->MoveTo(angle_deg);
  if (Aborted()) return AbortedStatus();
  ER_RETURN_IF_ERROR(s.Prefixed("turntable move"));
  SetState(ScanState::kSettling);
  s = dev_.turntable->WaitSettled(settled_ns);
  if (Aborted()) return AbortedStatus();
  return s.Prefixed("turntable settle");
}

Status Sequencer::SetLights(int on_id, Nanos& switched_ns) {
  switched_ns = 0;
  for (auto& [id, light] : dev_.lights) {
    Nanos t = 0;
    ER_RETURN_IF_ERROR(light->Set(id == on_id, t).Prefixed("light " + std::to_string(id)));
    switched_ns = std::max(switched_ns, t);
  }
  if (on_id >= 0 && !dev_.lights.count(on_id))
    return {Code::kInvalidArgument, "light " + std::to_string(on_id) + ": not configured"};
  return Status::Ok();
}

Status Sequencer::RangePass(const PassConfig& pass, SessionRecorder& rec) {
  if (!dev_.range_scanner)
    return {Code::kUnsupported, "the profile has a range pass but the rig has no range scanner"};
  Nanos switched = 0;
  ER_RETURN_IF_ERROR(SetLights(-1, switched));
  L()->info("range pass: {} stops, {} deg apart", pass.count, pass.step_deg);
  std::map<std::string, int> empty_stops;  // per laser
  for (int i = 0; i < pass.count; ++i) {
    const double angle = pass.start_deg + i * pass.step_deg;
    Nanos settled = 0;
    ER_RETURN_IF_ERROR(MoveAndSettle(angle, settled));
    SetState(ScanState::kCapturing);
    std::vector<hal::RangeCapture> caps;
    ER_RETURN_IF_ERROR(dev_.range_scanner->Scan(caps).Prefixed("range scan"));
    for (hal::RangeCapture& cap : caps) {
      FrameTag tag = StopTag(Pass::kRange, i, angle, dev_.turntable->MeasuredAngle(),
                             cap.capture_ns, settled, dev_.range_scanner->Name());
      tag.light_id = -1;
      tag.laser_on = true;
      tag.laser = cap.laser;
      tag.exposure_us = cap.exposure_us;
      tag.pixel_format = "PLY";
      tag.width = cap.scan.cols;
      tag.height = cap.scan.rows;
      ER_RETURN_IF_ERROR(rec.AddFrame(tag, RangeScanPlyBytes(cap.scan)));
      if (on_frame_) on_frame_(tag);
      // A stray peak or two (a glint, a moving edge) is no stripe: such a profile counts as empty.
      constexpr std::size_t kMinStripePoints = 3;
      const std::size_t points = cap.scan.ValidCount();
      if (points >= kMinStripePoints) continue;
      const int empty = ++empty_stops[cap.laser];
      L()->warn("range stop {} ({} deg): laser {} lit nothing (a range frame of {} points)", i,
                angle, cap.laser, points);
      // Most stops empty: the laser is not where the rig thinks it is.
      if (2 * empty > pass.count)
        return {Code::kFault, "range pass: laser " + cap.laser + " lit nothing at " +
                                  std::to_string(empty) + " of " + std::to_string(pass.count) +
                                  " stops; " + LaserFaultHint(cap.laser)};
    }
  }
  return Status::Ok();
}

Status Sequencer::CaptureFresh(Nanos settled_ns, Nanos switched_ns, hal::CameraFrame& frame,
                               ScanResult& result) {
  const Nanos timeout = Ms(config_.camera.timeout_ms);
  int stale = 0;
  int restarts = 0;
  for (;;) {
    if (Aborted()) return AbortedStatus();
    Status s = dev_.camera->Capture(frame, timeout);
    if (s.code() == Code::kTimeout) {
      if (++restarts > options_.max_camera_restarts)
        return {Code::kFault, "camera: no frame after " +
                                  std::to_string(options_.max_camera_restarts) +
                                  " restarts: " + s.message()};
      ++result.camera_restarts;
      L()->warn("camera: {}; restarting the stream", s.message());
      (void)dev_.camera->Stop();
      ER_RETURN_IF_ERROR(dev_.camera->Start().Prefixed("camera restart"));
      continue;
    }
    ER_RETURN_IF_ERROR(s.Prefixed("camera"));
    if (frame.exposure_start_ns < settled_ns || frame.exposure_start_ns < switched_ns) {
      ++result.discarded_frames;
      L()->debug("discarded frame {}: exposure began {:.1f} ms before the table settled / "
                 "the light switched",
                 frame.sequence,
                 ToMs(std::max(settled_ns, switched_ns) - frame.exposure_start_ns));
      if (++stale > options_.max_stale_frames)
        return {Code::kFault, "camera: " + std::to_string(stale) +
                                  " frames in a row exposed before the table settled"};
      continue;
    }
    return Status::Ok();
  }
}

Status Sequencer::WaitForPerson(Subject subject, int tilt) {
  const std::string what = subject == Subject::kBoard ? "board tilt " + std::to_string(tilt)
                                                      : std::string(SubjectName(subject)) + " pass";
  if (!dev_.button) return {Code::kInvalidArgument, what + ": the rig has no button to wait on"};
  SetState(ScanState::kWaiting);
  switch (subject) {
    case Subject::kWhiteCard:
      L()->info("calibration: hold the white card so that it fills the view, evenly lit, and press the button");
      break;
    case Subject::kBackdrop:
      L()->info("calibration: take everything off the table and press the button");
      break;
    default:
      L()->info("calibration: prop the board at tilt {} and press the button", tilt);
  }
  if (dev_.button_led) ER_RETURN_IF_ERROR(dev_.button_led->Set(true).Prefixed("button LED"));
  const Nanos deadline = clock_.Now() + static_cast<Nanos>(options_.person_timeout_s * 1e9);
  Status s;
  for (;;) {
    if (Aborted()) {
      s = AbortedStatus();
      break;
    }
    if (clock_.Now() > deadline) {
      s = {Code::kFault, what + ": no button press in " + std::to_string(options_.person_timeout_s) + " s"};
      break;
    }
    hal::Press press;
    const Status w = dev_.button->WaitPress(Ms(200), press);
    if (w.code() == Code::kTimeout) continue;
    s = w.Prefixed("button");
    if (s.ok() && press == hal::Press::kLong) s = AbortedStatus();
    break;
  }
  if (dev_.button_led) {
    const Status off = dev_.button_led->Set(false);
    if (s.ok()) s = off.Prefixed("button LED");
  }
  return s;
}

Status Sequencer::StopFrame(Pass kind, int step, double angle, Nanos settled_ns,
                            Nanos switched_ns, FrameTag base, SessionRecorder& rec,
                            ScanResult& result) {
  hal::CameraFrame frame;
  ER_RETURN_IF_ERROR(CaptureFresh(settled_ns, switched_ns, frame, result));
  const std::size_t expected =
      static_cast<std::size_t>(frame.width) * static_cast<std::size_t>(frame.height) * 3;
  if (frame.pixel_format == "RGB24" && frame.data.size() != expected)
    return {Code::kFault, "camera: " + std::to_string(frame.data.size()) + " bytes for a " +
                              std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                              " RGB24 frame"};
  FrameTag tag = StopTag(kind, step, angle, dev_.turntable->MeasuredAngle(),
                         frame.exposure_start_ns, settled_ns, dev_.camera->Name());
  tag.light_id = base.light_id;
  tag.laser_on = !base.laser.empty();
  tag.laser = base.laser;
  tag.board_tilt = base.board_tilt;
  tag.subject = base.subject;
  tag.exposure_us = frame.exposure_us;
  tag.gain = frame.gain;
  tag.white_balance = frame.white_balance;
  tag.pixel_format = frame.pixel_format;
  tag.width = frame.width;
  tag.height = frame.height;
  ER_RETURN_IF_ERROR(rec.AddFrame(tag, std::move(frame.data)));  // the writer owns the buffer
  if (on_frame_) on_frame_(tag);
  return Status::Ok();
}

Status Sequencer::CameraPass(const PassConfig& pass, Pass kind, int light_id, int board_tilt,
                             bool laser_frames, SessionRecorder& rec, ScanResult& result) {
  Nanos switched = 0;
  ER_RETURN_IF_ERROR(SetLights(light_id, switched));
  ER_RETURN_IF_ERROR(dev_.camera->Configure(CameraSettingsOf(1.0)).Prefixed("camera configure"));
  ER_RETURN_IF_ERROR(dev_.camera->Start().Prefixed("camera start"));
  // A calibration stop may also image each laser's stripe on the board.
  std::vector<std::string> lasers;
  if (laser_frames && dev_.range_scanner) lasers = config_.range_scanner.lasers;
  L()->info("{} pass, light {}{}: {} stops, {} deg apart, {} laser frame(s) a stop",
            PassName(kind), light_id,
            board_tilt >= 0 ? ", board tilt " + std::to_string(board_tilt) : std::string(),
            pass.count, pass.step_deg, lasers.size());

  Status s;
  for (int i = 0; i < pass.count && s.ok(); ++i) {
    const double angle = pass.start_deg + i * pass.step_deg;
    Nanos settled = 0;
    s = MoveAndSettle(angle, settled);
    if (!s.ok()) break;
    SetState(ScanState::kCapturing);
    FrameTag base;
    base.light_id = light_id;
    base.board_tilt = board_tilt;
    base.subject = kind == Pass::kCalibration ? pass.subject : Subject::kNone;
    s = StopFrame(kind, i, angle, settled, switched, base, rec, result);
    for (std::size_t l = 0; l < lasers.size() && s.ok(); ++l) {
      Nanos on_ns = 0, off_ns = 0;
      s = dev_.range_scanner->SetLaser(lasers[l], true, on_ns).Prefixed("laser " + lasers[l]);
      base.laser = lasers[l];
      if (s.ok()) s = StopFrame(kind, i, angle, settled, std::max(switched, on_ns), base, rec, result);
      const Status off = dev_.range_scanner->SetLaser(lasers[l], false, off_ns);
      if (s.ok()) s = off.Prefixed("laser " + lasers[l] + " off");
    }
  }
  Status stop = dev_.camera->Stop();
  if (!stop.ok()) L()->warn("camera stop: {}", stop.ToString());
  return s;
}

hal::CameraSettings Sequencer::CameraSettingsOf(double exposure_factor) const {
  const CameraConfig& cc = config_.camera;
  hal::CameraSettings settings;
  settings.width = cc.width;
  settings.height = cc.height;
  settings.pixel_format = cc.pixel_format;
  settings.exposure_us = cc.exposure_us * exposure_factor;
  settings.gain = cc.gain;
  for (std::size_t i = 0; i < 3 && i < cc.white_balance.size(); ++i)
    settings.white_balance[i] = cc.white_balance[i];
  return settings;
}

Status Sequencer::WhiteCardPass(const PassConfig& pass, int light_id, SessionRecorder& rec,
                                ScanResult& result) {
  Nanos switched = 0, settled = 0;
  ER_RETURN_IF_ERROR(SetLights(light_id, switched));
  ER_RETURN_IF_ERROR(MoveAndSettle(pass.start_deg, settled));
  L()->info("white-card pass, light {}: {} exposures, {} frames each", light_id, pass.exposures.size(), pass.count);
  Status s;
  for (std::size_t e = 0; e < pass.exposures.size() && s.ok(); ++e) {
    s = dev_.camera->Configure(CameraSettingsOf(pass.exposures[e])).Prefixed("camera configure");
    if (s.ok()) s = dev_.camera->Start().Prefixed("camera start");
    if (!s.ok()) break;
    SetState(ScanState::kCapturing);
    // Frames exposed before the new exposure took effect would carry the old one: the frame's
    // own exposure_us (its metadata) is what the tag records and the host reads.
    const Nanos configured = clock_.Now();
    for (int i = 0; i < pass.count && s.ok(); ++i) {
      FrameTag base;
      base.light_id = light_id;
      base.subject = Subject::kWhiteCard;
      s = StopFrame(Pass::kCalibration, static_cast<int>(e) * pass.count + i, pass.start_deg, settled,
                    std::max(switched, configured), base, rec, result);
    }
    const Status stop = dev_.camera->Stop();
    if (!stop.ok()) L()->warn("camera stop: {}", stop.ToString());
  }
  return s;
}

void Sequencer::SafeState(bool halt) {
  if (halt) dev_.turntable->Halt();
  Status s = dev_.turntable->Enable(false);
  if (!s.ok()) L()->error("turntable disable: {}", s.ToString());
  Nanos t = 0;
  for (auto& [id, light] : dev_.lights) {
    s = light->Set(false, t);
    if (!s.ok()) L()->error("light {} off: {}", id, s.ToString());
  }
}

Status Sequencer::SpoolAttachments(SessionRecorder& rec) {
  for (hal::Device* d : dev_.AttachmentSources()) {
    if (!d) continue;
    for (const hal::Attachment& a : d->Attachments())
      ER_RETURN_IF_ERROR(rec.AddAttachment(a.name, a.bytes).Prefixed(d->Name()));
  }
  return Status::Ok();
}

}  // namespace er
