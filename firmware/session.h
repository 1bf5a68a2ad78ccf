#pragma once
// The session recorder: one per scan. It names the session, hands out sequence numbers (per
// session, from 0, one per message of any type), builds the start / frame / attachment / end
// messages of protocol.md and spools each one before anything may send it.
//
// Frames and attachments are written by a SpoolWriter thread, so the write and fsync of one
// frame overlap the next move. A frame counts (frames(), messages(), `notify`) only once it is
// durable. A write that fails is returned by the next AddFrame / AddAttachment / Flush; the
// messages queued behind it were not written, and numbering resumes at the failed seq, so what
// the spool holds is always seqs 0..messages()-1 and the session end can still follow them.
// Begin and End are written synchronously (End after everything before it is durable).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "common/frame_tag.h"
#include "common/rig_config.h"
#include "common/status.h"
#include "firmware/spool.h"
#include "firmware/spool_writer.h"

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
  // `notify` is called after every spooled message (the uplink's Notify), in the writer's
  // thread; may be empty.
  SessionRecorder(Spool& spool, std::function<void()> notify,
                  std::string session_id = NewSessionId(), SpoolWriterOptions writer = {});

  // seq 0: the session start (profile, rig name, calibration, passes; payload = the config).
  // Each pass records "lasers", the laser of each frame a stop gives ("" = none on): a range
  // pass's are `range_lasers` (the scanner's, one frame each), a calibration pass's are "" and
  // then each of $.range_scanner.lasers, a colour pass's [""]. A calibration pass also records
  // "laser_lights", the lights whose stops give the laser frames (its first light; the other
  // lights' stops give the "" frame only).
  Status Begin(const RigConfig& config, const std::string& profile_name,
               const ProfileConfig& profile, const std::vector<std::string>& range_lasers = {});
  // A frame: fills in tag.session_id, tag.seq and tag.payload_crc32c, then queues it for the
  // spool (the vector overload takes the buffer over instead of copying it).
  Status AddFrame(FrameTag tag, std::span<const std::uint8_t> payload);
  Status AddFrame(FrameTag tag, std::vector<std::uint8_t>&& payload);
  Status AddAttachment(const std::string& name, std::span<const std::uint8_t> bytes);
  // Waits until everything added is durable; the write error, if one happened since the last
  // error was returned.
  Status Flush();
  // The session end, after everything before it is durable (a write error found then is
  // returned instead, and the end is not written: the caller's status would be stale).
  // `status` is "complete", "aborted" or "fault". `extra` (an object) adds keys to the end tag
  // (the scan's health counters, e.g. "missed_steps").
  Status End(const std::string& status, const std::string& reason,
             const nlohmann::json& extra = nlohmann::json::object());

  const std::string& session_id() const { return session_id_; }
  std::uint64_t messages() const { return durable_.load(); }  // durable in the spool so far
  FrameCounts frames() const;                                  // durable frames per pass

 private:
  // Queues one message; `pass` (frames only) is counted once it is durable.
  Status Put(MessageType type, const nlohmann::json& tag, std::vector<std::uint8_t> payload,
             const Pass* pass = nullptr);
  SpoolWriter::Durable OnDurable(const Pass* pass);
  // Turns a writer error into the returned Status and rewinds the numbering to the failed seq.
  Status Rewind(Status error);

  Spool& spool_;
  std::function<void()> notify_;
  std::string session_id_;
  std::uint64_t next_seq_ = 0;          // seq of the next message handed to the writer
  std::atomic<std::uint64_t> durable_{0};
  mutable std::mutex frames_mu_;
  FrameCounts frames_;                  // durable frames; written by the writer thread
  SpoolWriter writer_;                  // last: its thread stops before the members above go
};

}  // namespace er
