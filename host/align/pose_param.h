#pragma once
// The minimal pose parameterisation the search moves in: a left perturbation of cam_from_X,
// a rotation about a centre point (the object's, in the camera frame) followed by a
// translation, both in camera axes:  p' = R(w) (p - c) + c + t.
// The 6 parameters are scaled to pixels: a unit change of any of them moves an object point at
// the object's radius by about one pixel, so one step size fits all six.
#include <Eigen/Core>

#include "common/geometry.h"

namespace er {

using Vec6 = Eigen::Matrix<double, 6, 1>;

struct PixelScales {
  double rot = 1;       // radians per unit
  double trans_xy = 1;  // metres per unit, across the view
  double trans_z = 1;   // metres per unit, along the view
};

// For an object of this radius whose centre lies at depth z in front of the camera.
PixelScales ScalesFor(double depth_m, double radius_m, const Intrinsics& k);

// L(theta) * pose.
Pose3 ApplyLocal(const Pose3& pose, const Vec3& centre_cam, const Vec6& theta, const PixelScales& s);
// The theta with ApplyLocal(ref, centre_cam, theta) == pose.
Vec6 LocalLog(const Pose3& pose, const Pose3& ref, const Vec3& centre_cam, const PixelScales& s);
// d p' / d theta at theta = 0 for a point p (camera frame): a 3x6 block written into `j` at
// column `col`.
void LocalJacobian(const Vec3& p_cam, const Vec3& centre_cam, const PixelScales& s,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> j, int col);
// d (pixel) / d p for a point in the camera frame (2x3).
Eigen::Matrix<double, 2, 3> ProjectionJacobian(const Vec3& p_cam, const Intrinsics& k);

}  // namespace er
