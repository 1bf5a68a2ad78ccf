#include "common/geometry.h"

#include <cmath>

namespace er {

Pose3 TableFromWorld(double angle_deg) {
  Pose3 p = Pose3::Identity();
  p.linear() = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, Vec3::UnitZ()).toRotationMatrix();
  return p;
}

nlohmann::json PoseToJson(const Pose3& pose) {
  nlohmann::json j = nlohmann::json::array();
  const Mat4 m = pose.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) j.push_back(m(r, c));
  return j;
}

Status PoseFromJson(const nlohmann::json& j, Pose3& out, const std::string& path) {
  if (!j.is_array() || j.size() != 16)
    return {Code::kInvalidArgument, path + ": expected a 4x4 row-major array of 16 numbers"};
  Mat4 m;
  for (int i = 0; i < 16; ++i) {
    if (!j[i].is_number())
      return {Code::kInvalidArgument, path + "[" + std::to_string(i) + "]: expected a number"};
    m(i / 4, i % 4) = j[i].get<double>();
    if (!std::isfinite(m(i / 4, i % 4)))
      return {Code::kInvalidArgument, path + "[" + std::to_string(i) + "]: not finite"};
  }
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    return {Code::kInvalidArgument, path + ": last row must be 0 0 0 1"};
  const Mat3 r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Mat3::Identity()).norm() > 1e-4 || r.determinant() < 0)
    return {Code::kInvalidArgument, path + ": the 3x3 block is not a rotation"};
  out = Pose3::Identity();
  // Re-orthonormalise so that small print rounding does not accumulate.
  Eigen::JacobiSVD<Mat3> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  out.linear() = svd.matrixU() * svd.matrixV().transpose();
  out.translation() = m.topRightCorner<3, 1>();
  return Status::Ok();
}

nlohmann::json IntrinsicsToJson(const Intrinsics& k) {
  return {{"width", k.width}, {"height", k.height}, {"fx", k.fx},
          {"fy", k.fy},       {"cx", k.cx},         {"cy", k.cy},
          {"distortion", {k.k1, k.k2, k.p1, k.p2, k.k3}}};
}

Status IntrinsicsFromJson(const nlohmann::json& j, Intrinsics& out, const std::string& path) {
  if (!j.is_object()) return {Code::kInvalidArgument, path + ": expected an object"};
  for (const char* key : {"width", "height", "fx", "fy", "cx", "cy"}) {
    if (!j.contains(key) || !j[key].is_number())
      return {Code::kInvalidArgument, path + "." + key + ": expected a number"};
  }
  out.width = j["width"].get<int>();
  out.height = j["height"].get<int>();
  out.fx = j["fx"].get<double>();
  out.fy = j["fy"].get<double>();
  out.cx = j["cx"].get<double>();
  out.cy = j["cy"].get<double>();
  if (out.width <= 0 || out.height <= 0 || out.fx <= 0 || out.fy <= 0)
    return {Code::kInvalidArgument, path + ": width, height, fx and fy must be positive"};
  out.k1 = out.k2 = out.p1 = out.p2 = out.k3 = 0.0;
  if (j.contains("distortion")) {
    const nlohmann::json& d = j["distortion"];
    if (!d.is_array() || d.size() != 5)
      return {Code::kInvalidArgument, path + ".distortion: expected [k1, k2, p1, p2, k3]"};
    double* dst[5] = {&out.k1, &out.k2, &out.p1, &out.p2, &out.k3};
    for (int i = 0; i < 5; ++i) {
      if (!d[i].is_number() || !std::isfinite(d[i].get<double>()) || std::abs(d[i].get<double>()) > 100)
        return {Code::kInvalidArgument,
                path + ".distortion[" + std::to_string(i) + "]: expected a number in [-100, 100]"};
      *dst[i] = d[i].get<double>();
    }
  }
  return Status::Ok();
}

Pose3 PoseFromRotVec(const Vec3& rotvec, const Vec3& t) {
  Pose3 p = Pose3::Identity();
  const double angle = rotvec.norm();
  if (angle > 0) p.linear() = Eigen::AngleAxisd(angle, rotvec / angle).toRotationMatrix();
  p.translation() = t;
  return p;
}

Pose3 LookAt(const Vec3& eye, const Vec3& target, const Vec3& up) {
  const Vec3 z = (target - eye).normalized();
  const Vec3 y = -(up - up.dot(z) * z).normalized();  // image y points down, away from `up`
  const Vec3 x = y.cross(z);                           // right-handed: x = y x z
  Mat3 r;  // rows: camera axes expressed in X
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  Pose3 cam_from_x = Pose3::Identity();
  cam_from_x.linear() = r;
  cam_from_x.translation() = -r * eye;
  return cam_from_x;
}

}  // namespace er
