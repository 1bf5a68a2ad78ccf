#pragma once
// The one camera model every stage maps pixels and rays through: a pinhole with OpenCV's lens
// distortion (radial k1, k2, k3; tangential p1, p2), as COLMAP's OPENCV model and OpenCV's
// calib3d define it. Zero distortion is the plain pinhole (imported data, ideal lenses).
//
// Pixel convention: the top-left corner of the image is (0, 0) and pixel (i, j)'s centre is at
// (i + 0.5, j + 0.5), so a centred principal point is cx = width / 2. OpenCV puts pixel centres
// at integers: cx_opencv = cx - 0.5 (and likewise cy); fx, fy and the distortion are the same.
#include <cmath>

#include <Eigen/Core>

namespace er {

struct Intrinsics {
  int width = 640;
  int height = 480;
  double fx = 800.0;
  double fy = 800.0;
  double cx = 320.0;
  double cy = 240.0;
  // OpenCV's distortion on normalised coordinates (x, y) = (X / Z, Y / Z), in OpenCV's order.
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;

  Eigen::Matrix3d K() const;
  bool HasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
  // The same lens sampled at another resolution of the same field of view (the distortion acts
  // on normalised coordinates, so it is unchanged).
  Intrinsics Scaled(int new_width, int new_height) const;
  // The same camera without its distortion (the pinhole an undistorted image follows).
  Intrinsics Pinhole() const;

  // Normalised undistorted -> normalised distorted coordinates. A template so that the hot
  // loops of the host stages can run it in float.
  template <typename T>
  Eigen::Matrix<T, 2, 1> Distort(T x, T y) const {
    const T r2 = x * x + y * y;
    const T radial = T(1) + r2 * (T(k1) + r2 * (T(k2) + r2 * T(k3)));
    return {x * radial + T(2 * p1) * x * y + T(p2) * (r2 + T(2) * x * x),
            y * radial + T(p1) * (r2 + T(2) * y * y) + T(2 * p2) * x * y};
  }
  // The inverse of Distort by Newton's method on its Jacobian (OpenCV's fixed-point iteration
  // diverges at the edge of strongly distorted lenses).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& xd) const;
  // d Distort / d (x, y) at an undistorted normalised point.
  Eigen::Matrix2d DistortJacobian(double x, double y) const;

  // Pixel of a point in the camera frame (z > 0 assumed by the caller).
  template <typename T>
  Eigen::Matrix<T, 2, 1> ProjectT(const Eigen::Matrix<T, 3, 1>& p_cam) const {
    const Eigen::Matrix<T, 2, 1> d = Distort<T>(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z());
    return {T(fx) * d.x() + T(cx), T(fy) * d.y() + T(cy)};
  }
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const { return ProjectT<double>(p_cam); }
  // d pixel / d p_cam (2 x 3), distortion included.
  Eigen::Matrix<double, 2, 3> ProjectJacobian(const Eigen::Vector3d& p_cam) const;
  // The ray through pixel (u, v) in the camera frame, z = 1.
  Eigen::Vector3d Unproject(double u, double v) const;
};

}  // namespace er
