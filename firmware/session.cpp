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
                                 std::string session_id)
    : spool_(spool), notify_(std::move(notify)), session_id_(std::move(session_id)) {}

Status SessionRecorder::Put(MessageType type, const nlohmann::json& tag,
                            std::span<const std::uint8_t> payload) {
  const std::vector<std::uint8_t> prefix = EncodePrefix(type, tag.dump(), payload);
  ER_RETURN_IF_ERROR(spool_.Put(session_id_, next_seq_, type, prefix, payload));
  ++next_seq_;
  if (notify_) notify_();
  return Status::Ok();
}

Status SessionRecorder::Begin(const RigConfig& config, const std::string& profile_name,
                              const ProfileConfig& profile) {
  nlohmann::json passes = nlohmann::json::array();
  for (const PassConfig& p : profile.passes)
    passes.push_back({{"pass", p.pass},
                      {"count", p.count},
                      {"step_deg", p.step_deg},
                      {"start_deg", p.start_deg},
                      {"lights", p.lights}});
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
  return Put(MessageType::kSessionStart, tag,
             {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

Status SessionRecorder::AddFrame(FrameTag tag, std::span<const std::uint8_t> payload) {
  tag.session_id = session_id_;
  tag.seq = next_seq_;
  tag.payload_crc32c = Crc32c(0, payload.data(), payload.size());
  ER_RETURN_IF_ERROR(Put(MessageType::kFrame, tag.ToJson(), payload));
  frames_.Add(tag.pass);
  return Status::Ok();
}

Status SessionRecorder::AddAttachment(const std::string& name,
                                      std::span<const std::uint8_t> bytes) {
  nlohmann::json tag = {{"session_id", session_id_}, {"seq", next_seq_}, {"name", name}};
  return Put(MessageType::kAttachment, tag, bytes);
}

Status SessionRecorder::End(const std::string& status, const std::string& reason,
                            const nlohmann::json& extra) {
  nlohmann::json tag = {
      {"session_id", session_id_},
      {"seq", next_seq_},
      {"status", status},
      {"reason", reason},
      {"frames",
       {{"range", frames_.range}, {"colour", frames_.colour}, {"calibration", frames_.calibration}}},
      {"messages", next_seq_ + 1}};
  if (extra.is_object())
    for (const auto& [k, v] : extra.items()) tag.emplace(k, v);
  return Put(MessageType::kSessionEnd, tag, {});
}

}  // namespace er
