#include "firmware/session.h"

#include <cstdio>
#include <ctime>
#include <random>

#include "common/crc32c.h"
#include "common/wire.h"

namespace er {

std::string MakeSessionId(std::chrono::system_clock::time_point t, std::uint32_t random) {
  const std::time_t secs = std::chrono::system_clock::to_time_t(t);
  std::tm utc{};
  gmtime_r(&secs, &utc);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%04d%02d%02dT%02d%02d%02dZ-%04x", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<unsigned>(random & 0xFFFFu));
  return buf;
}

std::string NewSessionId() {
  std::random_device rd;
  return MakeSessionId(std::chrono::system_clock::now(), rd());
}

void FrameCounts::Add(Pass p) {
  switch (p) {
    case Pass::kRange: ++range; break;
    case Pass::kColour: ++colour; break;
    case Pass::kCalibration: ++calibration; break;
  }
}

int FrameCounts::Of(Pass p) const {
  switch (p) {
    case Pass::kRange: return range;
    case Pass::kColour: return colour;
    case Pass::kCalibration: return calibration;
  }
  return 0;
}

SessionRecorder::SessionRecorder(er::Spool& spool, std::function<void()> notify,
                                 std::string session_id, SpoolWriterOptions writer)
    : spool_(spool),
      notify_(std::move(notify)),
      session_id_(std::move(session_id)),
      writer_(spool, writer) {}

FrameCounts SessionRecorder::frames() const {
  std::lock_guard<std::mutex> lock(frames_mu_);
  return frames_;
}

Status SessionRecorder::Rewind(Status error) {
  next_seq_ = writer_.ClearError();
  return error;
}

SpoolWriter::Durable SessionRecorder::OnDurable(const Pass* pass) {
  const bool counts_frame = pass != nullptr;
  const Pass kind = counts_frame ? *pass : Pass::kColour;
  return [this, counts_frame, kind] {
    if (counts_frame) {
      std::lock_guard<std::mutex> lock(frames_mu_);
      frames_.Add(kind);
    }
    ++durable_;
    if (notify_) notify_();
  };
}

Status SessionRecorder::Put(MessageType type, const nlohmann::json& tag,
                            std::vector<std::uint8_t> payload, const Pass* pass) {
  std::vector<std::uint8_t> prefix = EncodePrefix(type, tag.dump(), payload);
  Status s = writer_.Submit(session_id_, next_seq_, type, std::move(prefix), std::move(payload),
                            OnDurable(pass));
  if (!s.ok()) return Rewind(s);
  ++next_seq_;
  return Status::Ok();
}

Status SessionRecorder::Flush() {
  Status s = writer_.Flush();
  if (!s.ok()) return Rewind(s);
  return Status::Ok();
}

Status SessionRecorder::Begin(const RigConfig& config, const std::string& profile_name,
                              const ProfileConfig& profile,
                              const std::vector<std::string>& range_lasers) {
  std::vector<std::string> calibration_lasers{""};
  for (const std::string& l : config.range_scanner.lasers) calibration_lasers.push_back(l);
  nlohmann::json passes = nlohmann::json::array();
  for (const PassConfig& p : profile.passes) {
    const bool board = p.pass == "calibration" && p.subject == Subject::kBoard;
    const std::vector<std::string> lasers = p.pass == "range" ? range_lasers
                                            : board           ? calibration_lasers
                                                              : std::vector<std::string>{""};
    passes.push_back({{"pass", p.pass},
                      {"count", p.count},
                      {"step_deg", p.step_deg},
                      {"start_deg", p.start_deg},
                      {"lights", p.lights},
                      {"lasers", lasers}});
    if (p.board_tilts > 0) passes.back()["board_tilts"] = p.board_tilts;
    if (p.pass == "calibration") passes.back()["subject"] = SubjectName(p.subject);
    if (board) passes.back()["laser_lights"] = std::vector<int>{p.lights.empty() ? -1 : p.lights.front()};
    if (p.subject == Subject::kWhiteCard && p.pass == "calibration") passes.back()["exposures"] = p.exposures;
  }
  const auto unix_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count();
  nlohmann::json tag = {{"session_id", session_id_},
                        {"seq", next_seq_},
                        {"profile", profile_name},
                        {"rig_name", config.name},
                        {"started_unix_ms", static_cast<std::int64_t>(unix_ms)},
                        {"calibration", config.calibration.ToJson()},
                        {"passes", passes}};
  const std::string text = config.source.dump(2);
  ER_RETURN_IF_ERROR(Put(MessageType::kSessionStart, tag,
                         std::vector<std::uint8_t>(text.begin(), text.end())));
  return Flush();  // a spool that cannot take the start fails the scan before anything moves
}

Status SessionRecorder::AddFrame(FrameTag tag, std::span<const std::uint8_t> payload) {
  return AddFrame(std::move(tag), std::vector<std::uint8_t>(payload.begin(), payload.end()));
}

Status SessionRecorder::AddFrame(FrameTag tag, std::vector<std::uint8_t>&& payload) {
  tag.session_id = session_id_;
  tag.seq = next_seq_;
  const Pass pass = tag.pass;
  // The checksums and the tag are made in the writer thread, off the sequencer's time.
  auto make_prefix = [tag = std::move(tag)](std::span<const std::uint8_t> p) mutable {
    tag.payload_crc32c = Crc32c(0, p.data(), p.size());
    return EncodePrefix(MessageType::kFrame, tag.ToJson().dump(), p);
  };
  Status s = writer_.Submit(session_id_, next_seq_, MessageType::kFrame, std::move(make_prefix),
                            std::move(payload), OnDurable(&pass));
  if (!s.ok()) return Rewind(s);
  ++next_seq_;
  return Status::Ok();
}

Status SessionRecorder::AddAttachment(const std::string& name,
                                      std::span<const std::uint8_t> bytes) {
  nlohmann::json tag = {{"session_id", session_id_}, {"seq", next_seq_}, {"name", name}};
  return Put(MessageType::kAttachment, tag, std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
}

Status SessionRecorder::End(const std::string& status, const std::string& reason,
                            const nlohmann::json& extra) {
  // The end's counts are of durable frames only.
  ER_RETURN_IF_ERROR(Flush());
  const FrameCounts counts = frames();
  nlohmann::json tag = {
      {"session_id", session_id_},
      {"seq", next_seq_},
      {"status", status},
      {"reason", reason},
      {"frames",
       {{"range", counts.range}, {"colour", counts.colour}, {"calibration", counts.calibration}}},
      {"messages", next_seq_ + 1}};
  if (extra.is_object())
    for (const auto& [k, v] : extra.items()) tag.emplace(k, v);
  ER_RETURN_IF_ERROR(Put(MessageType::kSessionEnd, tag, {}));
  return Flush();
}

}  // namespace er
