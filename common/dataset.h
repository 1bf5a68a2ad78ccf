#pragma once
// The dataset folder: one folder per capture, written by `etex receive`, read by every stage.
//
//   <capture>/capture.json       session id, profile, status (receiving|complete|aborted),
//                                frame counts per pass; rewritten atomically as frames arrive
//   <capture>/rig-config.json    the rig-config the scan ran with
//   <capture>/calibration.json   the calibration the scan ran with (CalibrationConfig::ToJson)
//   <capture>/tags.jsonl         one FrameTag JSON per line, in arrival order, fsync'd per line
//   <capture>/colour/<seq>.png   8-bit RGB PNG, seq zero-padded to 6 digits
//   <capture>/range/<seq>.ply    binary PLY range scan (common/range_scan.h layout)
//   <capture>/calibration/<seq>.png
//   <capture>/ground_truth/...   only from a simulated rig: mesh.ply, poses.json,
//                                table_angles.json (kept apart so no stage mistakes it for data)
//   <capture>/<stage>/...        later stages' outputs (mesh/, poses/, model/, report/)
//
// capture.json keys: session_id, profile, rig_name, started_unix_ms, passes (as in the session
// start), status, start_seq and start_crc32c (once the session start is stored), attachments
// ([{seq, name, bytes, crc32c}]), end ({seq, status, reason, frames, messages} from the session
// end), received (frames per pass; refreshed while receiving, tags.jsonl is the authority).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/frame_tag.h"
#include "common/status.h"

namespace er {

// Path of a frame's file relative to the capture folder, from its tag.
std::string FrameFileName(const FrameTag& tag);

// Attachments may only land under these folders, by a relative path without "..".
bool IsSafeAttachmentName(const std::string& name);

// File names inside a capture folder.
inline constexpr const char* kCaptureFile = "capture.json";
inline constexpr const char* kTagsFile = "tags.jsonl";
inline constexpr const char* kRigConfigFile = "rig-config.json";
inline constexpr const char* kCalibrationFile = "calibration.json";

struct CaptureSummary {
  std::string session_id;
  std::string status;                    // "receiving" | "complete" | "aborted"
  std::string profile;
  std::map<std::string, int> expected;   // per pass, from the session-end record (when present)
  std::map<std::string, int> received;   // per pass
  std::string reason;                    // the session end's reason (aborted / fault), if any
};

// What `etex info` and every stage get from a capture folder.
struct Dataset {
  std::string dir;
  CaptureSummary summary;
  nlohmann::json rig_config;
  nlohmann::json calibration;
  std::vector<FrameTag> tags;            // sorted by seq
  std::vector<std::string> problems;     // every inconsistency found by Check(); empty when sound
  nlohmann::json capture;                // capture.json as read (passes, attachments, end)
  std::vector<std::uint64_t> missing_seqs;  // seqs of the session that are not stored

  // Frames of one pass (and light id, -1 = any), in step order.
  std::vector<const FrameTag*> Frames(Pass pass, int light_id = -1) const;
  std::string PathOf(const FrameTag& tag) const;
};

// Reads the folder. Fails only when it is not a capture at all (no tags.jsonl / capture.json);
// everything else wrong is listed in Dataset::problems when `check` is set: missing or extra
// files, files whose CRC32C differs from the tag, duplicate or missing sequence numbers,
// torn lines in tags.jsonl, counts that differ from the session-end record.
Status OpenDataset(const std::string& dir, Dataset& out, bool check = true);

}  // namespace er
