#pragma once
// The poses file: one camera pose per colour frame. Written by the simulated rig as ground
// truth (ground_truth/poses.json) and by `etex align`; read by `etex compress` and later stages.
//   {"frames": [{"seq": 7, "file": "colour/000007.png", "light_id": 0, "table_angle_deg": 3.0,
//                "cam_from_world": [16 numbers, row-major], "intrinsics": {...}}, ...]}
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "common/status.h"

namespace er {

struct FramePose {
  std::uint64_t seq = 0;
  std::string file;
  int light_id = -1;
  double table_angle_deg = 0;
  Pose3 cam_from_world = Pose3::Identity();
  Intrinsics intrinsics;
};

struct PosesFile {
  std::vector<FramePose> frames;
  nlohmann::json extra;  // stage-specific per-file fields (MI before/after, ...) kept as given
};

Status WritePoses(const std::string& path, const PosesFile& poses);
Status ReadPoses(const std::string& path, PosesFile& out);

}  // namespace er
