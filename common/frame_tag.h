#pragma once
// The tag every captured frame carries, on the wire (as the JSON header) and in the dataset
// (one JSON line per frame in tags.jsonl).
#include <array>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace er {

enum class Pass { kRange, kColour, kCalibration };
const char* PassName(Pass p);  // "range", "colour", "calibration"
bool ParsePass(const std::string& s, Pass& out);

// What a calibration pass images: the board (intrinsics, axis, laser planes, lights), a white
// card filling the view (the camera's response, white balance and vignetting) or the empty
// table (the backdrop the object's masks are cut against). kNone: not a calibration frame.
enum class Subject { kNone, kBoard, kWhiteCard, kBackdrop };
const char* SubjectName(Subject s);  // "none", "board", "white-card", "backdrop"
bool ParseSubject(const std::string& s, Subject& out);

struct FrameTag {
  std::string session_id;           // one per scan sequence, e.g. "20261213T131700Z-3f2a"
  std::uint64_t seq = 0;            // per session, unique, increasing; 0 is the session record
  Pass pass = Pass::kColour;
  int light_id = -1;                // which light was on; -1 when none (range pass)
  bool laser_on = false;
  std::string laser;                // the line of the laser that was on ($.range_scanner.lasers); "" when none or unknown
  int board_tilt = -1;              // calibration: index of the board's tilt (sim.board.tilts_deg); -1 when no board
  Subject subject = Subject::kNone; // calibration: what the person set up for the pass
  int step_index = 0;               // index of the table stop within the pass
  double commanded_angle_deg = 0;   // where the table was told to go
  double measured_angle_deg = 0;    // where the table says it is (encoder, step count or board)
  std::int64_t capture_ns = 0;      // CLOCK_MONOTONIC start of exposure
  std::int64_t settled_ns = 0;      // CLOCK_MONOTONIC time the table counted as settled
  double exposure_us = 0;
  double gain = 1;
  std::array<double, 3> white_balance{1, 1, 1};  // R, G, B gains
  std::string device;               // e.g. "sim-camera", "/dev/video0"
  std::string pixel_format;         // "RGB24" for colour, "PLY" for range scans
  int width = 0;                    // pixels, or grid columns for a range scan
  int height = 0;                   // pixels, or grid rows for a range scan
  std::uint32_t payload_crc32c = 0; // of the payload alone, so a stored file can be checked

  nlohmann::json ToJson() const;
  // Every missing or mistyped field is an error naming it.
  static Status FromJson(const nlohmann::json& j, FrameTag& out);
};

}  // namespace er
