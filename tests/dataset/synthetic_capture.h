#pragma once
// A small synthetic capture for tests: a session start, range and colour frames with made-up
// pixels and bytes, ground-truth attachments with known poses, and a session end; plus a
// temporary folder that removes itself.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "common/crc32c.h"
#include "common/dataset.h"
#include "common/frame_tag.h"
#include "common/geometry.h"
#include "common/image_io.h"
#include "common/wire.h"

namespace er::testing {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "er-test-XXXXXX").string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct SyntheticSpec {
  std::string session_id = "20261213T120000Z-test";
  int range = 2;
  int colour = 4;
  int width = 8;
  int height = 6;
  double range_step_deg = 30;
  double colour_step_deg = 90;
  bool truth = true;  // ground-truth attachments (camera_truth, scanner_truth, mesh)
};

struct SyntheticCapture {
  SyntheticSpec spec;
  std::vector<Message> messages;      // in seq order: start, frames, attachments, end
  std::vector<FrameTag> frame_tags;   // of the frame messages, in seq order
  std::vector<Pose3> true_poses;      // cam_from_world (colour) or scanner_from_world (range)
  std::vector<double> true_angles;    // per frame
  std::size_t end_index = 0;          // index of the session end in messages
};

inline std::uint32_t Crc(const std::vector<std::uint8_t>& b) { return Crc32c(0, b.data(), b.size()); }

inline Message FrameMessage(const FrameTag& t, std::vector<std::uint8_t> payload) {
  Message m;
  m.type = MessageType::kFrame;
  m.tag = t.ToJson();
  m.payload = std::move(payload);
  return m;
}

// What the receiver would get: the message through Encode and Decode.
inline Message ThroughWire(const Message& m) {
  Message out;
  const std::vector<std::uint8_t> bytes = Encode(m);
  if (Decode(bytes, WireLimits{}, out) != WireError::kNone) std::abort();
  return out;
}

inline SyntheticCapture MakeCapture(const SyntheticSpec& spec = {}) {
  SyntheticCapture c;
  c.spec = spec;
  std::mt19937 rng(1234);
  std::uint64_t seq = 0;
  const std::string& sid = spec.session_id;

  Message start;
  start.type = MessageType::kSessionStart;
  start.tag = {{"session_id", sid},
               {"seq", seq++},
               {"profile", "default"},
               {"rig_name", "test-rig"},
               {"started_unix_ms", 1765627200000},
               {"calibration", {{"camera", IntrinsicsToJson(Intrinsics{})}}},
               {"passes",
                {{{"pass", "range"}, {"count", spec.range}, {"step_deg", spec.range_step_deg},
                  {"start_deg", 0.0}, {"lights", nlohmann::json::array()}},
                 {{"pass", "colour"}, {"count", spec.colour}, {"step_deg", spec.colour_step_deg},
                  {"start_deg", 0.0}, {"lights", {0}}}}}};
  const std::string config = "{\n  \"name\": \"test-rig\"\n}";
  start.payload.assign(config.begin(), config.end());
  c.messages.push_back(start);

  nlohmann::json cam_truth = nlohmann::json::array();
  nlohmann::json scan_truth = nlohmann::json::array();
  const Intrinsics k{spec.width, spec.height, 10.0, 10.0, spec.width / 2.0, spec.height / 2.0};
  auto add_frame = [&](Pass pass, int step, double step_deg) {
    FrameTag t;
    t.session_id = sid;
    t.seq = seq++;
    t.pass = pass;
    t.light_id = pass == Pass::kRange ? -1 : 0;
    t.laser_on = pass == Pass::kRange;
    t.step_index = step;
    t.commanded_angle_deg = step * step_deg;
    t.measured_angle_deg = t.commanded_angle_deg + 0.01 * (step % 3);
    t.capture_ns = 5'000'000'000 + static_cast<std::int64_t>(t.seq) * 1'000'003;
    t.settled_ns = t.capture_ns - 1000;
    t.exposure_us = 8000;
    t.device = pass == Pass::kRange ? "sim-scanner" : "sim-camera";
    std::vector<std::uint8_t> payload;
    if (pass == Pass::kRange) {
      t.pixel_format = "PLY";
      t.width = 4;
      t.height = 3;
      const std::string head = "ply\nformat binary_little_endian 1.0\nend_header\n";
      payload.assign(head.begin(), head.end());
      for (int i = 0; i < 64; ++i) payload.push_back(static_cast<std::uint8_t>(rng()));
    } else {
      t.pixel_format = "RGB24";
      t.width = spec.width;
      t.height = spec.height;
      payload.resize(static_cast<std::size_t>(t.width) * t.height * 3);
      for (auto& b : payload) b = static_cast<std::uint8_t>(rng());
    }
    t.payload_crc32c = Crc(payload);
    const double true_deg = t.commanded_angle_deg + 0.05;
    const Pose3 sensor_from_table =
        LookAt(Vec3(0.6, -0.2 * (pass == Pass::kRange), 0.3), Vec3::Zero(), Vec3::UnitZ());
    const Pose3 sensor_from_world = sensor_from_table * TableFromWorld(true_deg);
    c.true_poses.push_back(sensor_from_world);
    c.true_angles.push_back(true_deg);
    if (pass == Pass::kRange)
      scan_truth.push_back({{"capture_ns", t.capture_ns}, {"table_angle_deg", true_deg},
                            {"scanner_from_world", PoseToJson(sensor_from_world)},
                            {"intrinsics", IntrinsicsToJson(k)}});
    else
      cam_truth.push_back({{"capture_ns", t.capture_ns}, {"table_angle_deg", true_deg},
                           {"cam_from_world", PoseToJson(sensor_from_world)},
                           {"intrinsics", IntrinsicsToJson(k)}, {"lights_on", {0}}});
    c.frame_tags.push_back(t);
    c.messages.push_back(FrameMessage(t, std::move(payload)));
  };
  for (int i = 0; i < spec.range; ++i) add_frame(Pass::kRange, i, spec.range_step_deg);
  for (int i = 0; i < spec.colour; ++i) add_frame(Pass::kColour, i, spec.colour_step_deg);

  if (spec.truth) {
    auto attach = [&](const std::string& name, const std::string& text) {
      Message a;
      a.type = MessageType::kAttachment;
      a.tag = {{"session_id", sid}, {"seq", seq++}, {"name", name}};
      a.payload.assign(text.begin(), text.end());
      c.messages.push_back(a);
    };
    attach("ground_truth/mesh.ply", "ply\nformat ascii 1.0\nend_header\n");
    attach("ground_truth/camera_truth.json", nlohmann::json{{"frames", cam_truth}}.dump());
    attach("ground_truth/scanner_truth.json", nlohmann::json{{"scans", scan_truth}}.dump());
  }
  Message end;
  end.type = MessageType::kSessionEnd;
  end.tag = {{"session_id", sid},
             {"seq", seq},
             {"status", "complete"},
             {"reason", ""},
             {"frames", {{"range", spec.range}, {"colour", spec.colour}, {"calibration", 0}}},
             {"messages", seq + 1}};
  c.end_index = c.messages.size();
  c.messages.push_back(end);
  for (Message& m : c.messages) m = ThroughWire(m);
  return c;
}

}  // namespace er::testing
