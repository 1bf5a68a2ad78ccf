#pragma once
// Stanford 3D Scanning Repository alignment files (bun.conf): lines
//   bmesh FILE tx ty tz qx qy qz qw
// with p_world = R(q)^T * p + t (R(q) the rotation of the unit quaternion), so
// world_from_scan = [R(q)^T | t]. "camera" and other lines are skipped.
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/status.h"

namespace er {

struct StanfordConfScan {
  std::string file;
  Pose3 world_from_scan = Pose3::Identity();
};

// Errors name the file and line.
Status ReadStanfordConf(const std::string& path, std::vector<StanfordConfScan>& out);

}  // namespace er
