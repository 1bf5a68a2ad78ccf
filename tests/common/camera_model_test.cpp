// The one camera model (common/camera_model.h): projection and its inverse through a strongly
// distorted lens, the Jacobian, scaling and the JSON form.
#include <gtest/gtest.h>

#include <random>

#include "common/geometry.h"

namespace er {
namespace {

// A wide lens with strong barrel distortion and some decentring, as a cheap webcam has.
Intrinsics StrongLens() {
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 520;
  k.fy = 515;
  k.cx = 331.5;
  k.cy = 236.25;
  k.k1 = -0.32;
  k.k2 = 0.12;
  k.p1 = 0.0015;
  k.p2 = -0.0021;
  k.k3 = -0.02;
  return k;
}

TEST(CameraModel, UnprojectInvertsProjectOverTheWholeImage) {
  const Intrinsics k = StrongLens();
  double worst = 0;
  for (double v = 0; v <= k.height; v += 8)
    for (double u = 0; u <= k.width; u += 8) {
      const Vec3 ray = k.Unproject(u, v);
      EXPECT_DOUBLE_EQ(ray.z(), 1.0);
      const Eigen::Vector2d back = k.Project(ray * 0.7);
      worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
    }
  EXPECT_LT(worst, 1e-9);
}

TEST(CameraModel, ProjectInvertsUnprojectForPointsInView) {
  const Intrinsics k = StrongLens();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-0.55, 0.55), z(0.2, 3.0);
  for (int i = 0; i < 2000; ++i) {
    const double depth = z(rng);
    const Vec3 p(xy(rng) * depth, xy(rng) * depth * 0.75, depth);
    const Eigen::Vector2d px = k.Project(p);
    const Vec3 ray = k.Unproject(px.x(), px.y()) * depth;
    ASSERT_LT((ray - p).norm(), 1e-9 * depth) << i;
  }
}

TEST(CameraModel, DistortionMovesTheCornersInwardForBarrel) {
  Intrinsics k = StrongLens();
  k.p1 = k.p2 = 0;
  const Vec3 corner_ray = k.Pinhole().Unproject(0, 0);
  const Eigen::Vector2d distorted = k.Project(corner_ray);
  // Barrel: a ray that the pinhole puts in the corner lands nearer the centre.
  EXPECT_GT(distorted.x(), 20);
  EXPECT_GT(distorted.y(), 20);
  // At the principal point the lens does nothing.
  const Eigen::Vector2d c = k.Project(Vec3(0, 0, 1));
  EXPECT_NEAR(c.x(), k.cx, 1e-12);
  EXPECT_NEAR(c.y(), k.cy, 1e-12);
}

TEST(CameraModel, ProjectJacobianMatchesFiniteDifferences) {
  const Intrinsics k = StrongLens();
  const Vec3 p(0.21, -0.13, 0.6);
  const Eigen::Matrix<double, 2, 3> j = k.ProjectJacobian(p);
  const double h = 1e-7;
  for (int c = 0; c < 3; ++c) {
    Vec3 a = p, b = p;
    a[c] += h;
    b[c] -= h;
    const Eigen::Vector2d fd = (k.Project(a) - k.Project(b)) / (2 * h);
    EXPECT_NEAR(j(0, c), fd.x(), 1e-3 * std::max(1.0, std::abs(fd.x()))) << c;
    EXPECT_NEAR(j(1, c), fd.y(), 1e-3 * std::max(1.0, std::abs(fd.y()))) << c;
  }
}

TEST(CameraModel, FloatProjectionAgreesWithDouble) {
  const Intrinsics k = StrongLens();
  const Vec3 p(-0.31, 0.2, 0.9);
  const Eigen::Vector2f f = k.ProjectT<float>(p.cast<float>());
  const Eigen::Vector2d d = k.Project(p);
  EXPECT_NEAR(f.x(), d.x(), 1e-3);
  EXPECT_NEAR(f.y(), d.y(), 1e-3);
}

TEST(CameraModel, ScaledKeepsTheLensAndTheRays) {
  const Intrinsics k = StrongLens();
  const Intrinsics half = k.Scaled(320, 240);
  EXPECT_EQ(half.k1, k.k1);
  EXPECT_EQ(half.p2, k.p2);
  // The same ray lands on the same place of the image at either resolution.
  const Vec3 ray = k.Unproject(100.5, 400.25);
  const Eigen::Vector2d px = half.Project(ray);
  EXPECT_NEAR(px.x(), 100.5 / 2, 1e-9);
  EXPECT_NEAR(px.y(), 400.25 / 2, 1e-9);
}

TEST(CameraModel, JsonCarriesTheDistortion) {
  const Intrinsics k = StrongLens();
  Intrinsics back;
  ASSERT_TRUE(IntrinsicsFromJson(IntrinsicsToJson(k), back, "$.k").ok());
  EXPECT_EQ(back.k1, k.k1);
  EXPECT_EQ(back.k2, k.k2);
  EXPECT_EQ(back.p1, k.p1);
  EXPECT_EQ(back.p2, k.p2);
  EXPECT_EQ(back.k3, k.k3);
  // A pinhole file (no "distortion") reads as a lens without distortion.
  nlohmann::json j = IntrinsicsToJson(k);
  j.erase("distortion");
  ASSERT_TRUE(IntrinsicsFromJson(j, back, "$.k").ok());
  EXPECT_FALSE(back.HasDistortion());
  j["distortion"] = {0.1, 0.2};
  const Status s = IntrinsicsFromJson(j, back, "$.k");
  EXPECT_NE(s.message().find("$.k.distortion"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace er
