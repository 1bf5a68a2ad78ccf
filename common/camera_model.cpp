#include "common/camera_model.h"

#include <Eigen/LU>

namespace er {

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Intrinsics Intrinsics::Scaled(int new_width, int new_height) const {
  Intrinsics k = *this;
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  k.fx *= sx;
  k.cx *= sx;
  k.fy *= sy;
  k.cy *= sy;
  k.width = new_width;
  k.height = new_height;
  return k;
}

Intrinsics Intrinsics::Pinhole() const {
  Intrinsics k = *this;
  k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0.0;
  return k;
}

Eigen::Matrix2d Intrinsics::DistortJacobian(double x, double y) const {
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double dradial_dr2 = k1 + r2 * (2 * k2 + 3 * r2 * k3);
  Eigen::Matrix2d j;
  j(0, 0) = radial + 2 * x * x * dradial_dr2 + 2 * p1 * y + 6 * p2 * x;
  j(0, 1) = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y;
  j(1, 0) = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y;
  j(1, 1) = radial + 2 * y * y * dradial_dr2 + 6 * p1 * y + 2 * p2 * x;
  return j;
}

Eigen::Vector2d Intrinsics::Undistort(const Eigen::Vector2d& xd) const {
  if (!HasDistortion()) return xd;
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d r = Distort<double>(x.x(), x.y()) - xd;
    if (r.squaredNorm() < 1e-28) break;
    const Eigen::Matrix2d j = DistortJacobian(x.x(), x.y());
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-12)) break;  // past the lens's fold: keep the last estimate
    x -= j.inverse() * r;
  }
  return x;
}

Eigen::Matrix<double, 2, 3> Intrinsics::ProjectJacobian(const Eigen::Vector3d& p) const {
  const double iz = 1.0 / p.z();
  const double x = p.x() * iz, y = p.y() * iz;
  Eigen::Matrix<double, 2, 3> dn;  // d (x, y) / d p
  dn << iz, 0, -x * iz, 0, iz, -y * iz;
  Eigen::Matrix2d f = Eigen::Matrix2d::Zero();
  f(0, 0) = fx;
  f(1, 1) = fy;
  return f * DistortJacobian(x, y) * dn;
}

Eigen::Vector3d Intrinsics::Unproject(double u, double v) const {
  const Eigen::Vector2d x = Undistort({(u - cx) / fx, (v - cy) / fy});
  return {x.x(), x.y(), 1.0};
}

}  // namespace er
