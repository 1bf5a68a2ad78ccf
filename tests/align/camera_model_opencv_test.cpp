// Our camera model against OpenCV's (cv::projectPoints, cv::undistortPoints): the same
// coefficients must put every point on the same pixel, once OpenCV's pixel-centre convention
// (centres at integers, ours at + 0.5) is accounted for.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "common/geometry.h"

namespace er {
namespace {

Intrinsics Lens() {
  Intrinsics k;
  k.fx = 905.3;
  k.fy = 902.1;
  k.cx = 326.4;
  k.cy = 236.9;
  k.k1 = -0.12;
  k.k2 = 0.09;
  k.p1 = 0.0008;
  k.p2 = -0.0011;
  k.k3 = -0.03;
  return k;
}

cv::Mat CameraMatrix(const Intrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx - 0.5, 0, k.fy, k.cy - 0.5, 0, 0, 1);
}
cv::Mat DistCoeffs(const Intrinsics& k) { return (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3); }

TEST(CameraModelOpenCV, ProjectAgreesWithProjectPoints) {
  const Intrinsics k = Lens();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> xy(-0.4, 0.4), z(0.3, 2.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 500; ++i) {
    const double d = z(rng);
    pts.emplace_back(xy(rng) * d, xy(rng) * d * 0.75, d);
  }
  std::vector<cv::Point2d> cv_px;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(k), DistCoeffs(k), cv_px);
  double worst = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d ours = k.Project(Vec3(pts[i].x, pts[i].y, pts[i].z));
    worst = std::max(worst, (ours - Eigen::Vector2d(cv_px[i].x + 0.5, cv_px[i].y + 0.5)).norm());
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(CameraModelOpenCV, UnprojectAgreesWithUndistortPoints) {
  const Intrinsics k = Lens();
  std::vector<cv::Point2d> px;
  for (int v = 20; v < 480; v += 40)
    for (int u = 20; u < 640; u += 40) px.emplace_back(u - 0.5, v - 0.5);
  std::vector<cv::Point2d> norm;
  // OpenCV's iterative undistortion, run long enough to converge at the corners.
  cv::undistortPoints(px, norm, CameraMatrix(k), DistCoeffs(k), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
  double worst = 0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Vec3 ray = k.Unproject(px[i].x + 0.5, px[i].y + 0.5);
    worst = std::max(worst, (Eigen::Vector2d(ray.x(), ray.y()) - Eigen::Vector2d(norm[i].x, norm[i].y)).norm());
  }
  EXPECT_LT(worst, 1e-8);
}

}  // namespace
}  // namespace er
