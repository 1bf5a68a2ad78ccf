#include "host/align/pose_param.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace er {

PixelScales ScalesFor(double depth_m, double radius_m, const Intrinsics& k) {
  const double f = 0.5 * (k.fx + k.fy);
  const double z = std::max(depth_m, 1e-3), r = std::max(radius_m, 1e-4);
  PixelScales s;
  s.rot = z / (f * r);
  s.trans_xy = z / f;
  s.trans_z = z * z / (f * r);
  return s;
}

Pose3 ApplyLocal(const Pose3& pose, const Vec3& centre_cam, const Vec6& theta, const PixelScales& s) {
  const Vec3 w = theta.head<3>() * s.rot;
  const Vec3 t(theta[3] * s.trans_xy, theta[4] * s.trans_xy, theta[5] * s.trans_z);
  Pose3 l = Pose3::Identity();
  const double angle = w.norm();
  if (angle > 0) l.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  l.translation() = centre_cam + t - l.linear() * centre_cam;
  return l * pose;
}

Vec6 LocalLog(const Pose3& pose, const Pose3& ref, const Vec3& centre_cam, const PixelScales& s) {
  const Pose3 m = pose * ref.inverse();
  const Eigen::AngleAxisd aa(m.linear());
  const Vec3 w = aa.axis() * aa.angle();
  const Vec3 t = m.translation() - centre_cam + m.linear() * centre_cam;
  Vec6 theta;
  theta << w / s.rot, t.x() / s.trans_xy, t.y() / s.trans_xy, t.z() / s.trans_z;
  return theta;
}

void LocalJacobian(const Vec3& p_cam, const Vec3& centre_cam, const PixelScales& s,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> j, int col) {
  const Vec3 q = p_cam - centre_cam;
  // d(R(w) q)/dw at w = 0 is -[q]x.
  Mat3 qx;
  qx << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
  j.block<3, 3>(0, col) = -qx * s.rot;
  j.block<3, 3>(0, col + 3).setZero();
  j(0, col + 3) = s.trans_xy;
  j(1, col + 4) = s.trans_xy;
  j(2, col + 5) = s.trans_z;
}

Eigen::Matrix<double, 2, 3> ProjectionJacobian(const Vec3& p, const Intrinsics& k) {
  return k.ProjectJacobian(p);
}

}  // namespace er
