#include "host/reconstruct/stanford_conf.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace er {

Status ReadStanfordConf(const std::string& path, std::vector<StanfordConfScan>& out) {
  std::ifstream in(path);
  if (!in) return {Code::kNotFound, path + ": cannot open"};
  out.clear();
  std::string line;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key) || key != "bmesh") continue;
    StanfordConfScan s;
    double t[3], q[4];
    if (!(ls >> s.file >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >> q[3]))
      return {Code::kDataLoss, path + ":" + std::to_string(lineno) +
                                   ": expected 'bmesh FILE tx ty tz qx qy qz qw'"};
    Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
    const double norm = quat.norm();
    if (!(std::abs(norm - 1.0) < 1e-3))
      return {Code::kDataLoss,
              path + ":" + std::to_string(lineno) + ": quaternion is not unit length"};
    quat.normalize();
    s.world_from_scan.linear() = quat.toRotationMatrix().transpose();
    s.world_from_scan.translation() = Vec3(t[0], t[1], t[2]);
    out.push_back(std::move(s));
  }
  return Status::Ok();
}

}  // namespace er
