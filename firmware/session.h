#pragma once
// The session recorder: one per scan. It names the session, hands out sequence numbers (per
// session, from 0, one per message of any type), builds the start / frame / attachment / end
// messages of protocol.md and spools each one before anything may send it.
#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <string>

#include "common/frame_tag.h"
#include "common/rig_config.h"
#include "common/status.h"
#include "firmware/spool.h"

namespace er {

// "YYYYMMDDTHHMMSSZ-xxxx": UTC time (so ids sort by age) and 16 random bits (two rigs or two
// scans in one second do not collide).
std::string MakeSessionId(std::chrono::system_clock::time_point t, std::uint32_t random);
std::string NewSessionId();

struct FrameCounts {
  int range = 0;
  int colour = 0;
  int calibration = 0;
  void Add(Pass p);
  int Of(Pass p) const;
};

class SessionRecorder {
 public:
  // `notify` is called after every spooled message (the uplink's Notify); may be empty.
  SessionRecorder(Spool& spool, std::function<void()> notify, std::string session_id = NewSessionId());

  // seq 0: the session start (profile, rig name, calibration, passes; payload = the config).
  Status Begin(const RigConfig& config, const std::string& profile_name,
               const ProfileConfig& profile);
  // A frame: fills in tag.session_id, tag.seq and tag.payload_crc32c, then spools.
  Status AddFrame(FrameTag tag, std::span<const std::uint8_t> payload);
  Status AddAttachment(const std::string& name, std::span<const std::uint8_t> bytes);
  // The session end; `status` is "complete", "aborted" or "fault". `extra` (an object) adds
  // keys to the end tag (the scan's health counters, e.g. "missed_steps").
  Status End(const std::string& status, const std::string& reason,
             const nlohmann::json& extra = nlohmann::json::object());

  const std::string& session_id() const { return session_id_; }
  std::uint64_t messages() const { return next_seq_; }  // spooled so far
  const FrameCounts& frames() const { return frames_; }

 private:
  Status Put(MessageType type, const nlohmann::json& tag, std::span<const std::uint8_t> payload);

  Spool& spool_;
  std::function<void()> notify_;
  std::string session_id_;
  std::uint64_t next_seq_ = 0;
  FrameCounts frames_;
};

}  // namespace er
