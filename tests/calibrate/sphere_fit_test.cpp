// The sphere fit on synthetic points of known centre and radius: exact points, noisy points of a
// cap (what a turntable's lasers see of a ball on the table), gross outliers, and the refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "host/calibrate/sphere_fit.h"

namespace er {
namespace {

const Vec3 kCentre(0.0031, -0.0022, 0.02);
constexpr double kRadius = 0.02;

// Points on the sphere above height z_min (table frame), with Gaussian radial noise.
std::vector<Vec3> Cap(int n, double z_min, double noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::normal_distribution<double> e(0, noise);
  std::vector<Vec3> out;
  while (static_cast<int>(out.size()) < n) {
    const Vec3 u = Vec3(g(rng), g(rng), g(rng)).normalized();
    const Vec3 p = kCentre + (kRadius + (noise > 0 ? e(rng) : 0.0)) * u;
    if (p.z() > z_min) out.push_back(p);
  }
  return out;
}

TEST(SphereFit, ExactPointsGiveTheSphere) {
  const SphereFit f = FitSphere(Cap(500, -1, 0, 1), SphereFitOptions{});
  EXPECT_NEAR((f.centre - kCentre).norm(), 0, 1e-9);
  EXPECT_NEAR(f.radius, kRadius, 1e-9);
  EXPECT_LT(f.rms, 1e-9);
  EXPECT_EQ(f.inliers, 500);
}

TEST(SphereFit, NoisyCapAboveTheTableGivesTheRadiusWithinAMicron) {
  // 50 um noise, the lower eighth of the ball hidden below 5 mm: the algebraic fit alone is
  // biased on a cap; the geometric refinement is not.
  const std::vector<Vec3> pts = Cap(20000, 0.005, 50e-6, 2);
  const SphereFit f = FitSphere(pts, SphereFitOptions{});
  EXPECT_NEAR(f.radius, kRadius, 1e-6);
  EXPECT_NEAR((f.centre - kCentre).norm(), 0, 2e-6);
  EXPECT_NEAR(f.rms, 50e-6, 5e-6);
  EXPECT_NEAR(f.sigma, 50e-6, 5e-6);
  // A 3-sigma cut of Gaussian noise keeps 99.7 % of the points.
  EXPECT_GT(f.inliers, 0.99 * pts.size());
}

TEST(SphereFit, OutliersAreRejected) {
  std::vector<Vec3> pts = Cap(5000, 0.002, 30e-6, 3);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-0.03, 0.03);
  // 10 % of stray points in the box around the ball (reflections, the table's edge).
  for (int i = 0; i < 500; ++i) pts.push_back(kCentre + Vec3(u(rng), u(rng), u(rng)));
  const SphereFit f = FitSphere(pts, SphereFitOptions{});
  EXPECT_NEAR(f.radius, kRadius, 3e-6);
  EXPECT_NEAR((f.centre - kCentre).norm(), 0, 5e-6);
  EXPECT_LT(f.rms, 40e-6);
  EXPECT_LT(f.inliers, 5000 + 25);  // few strays lie within 3 sigma (0.1 mm) of the surface
  EXPECT_GT(f.inliers, 4900);
  // Without the rejection the strays drag the fit far off.
  const SphereFit a = FitSphereAlgebraic(pts);
  EXPECT_GT(std::abs(a.radius - kRadius), 10 * std::abs(f.radius - kRadius));
}

TEST(SphereFit, TooFewPointsAreRefused) {
  try {
    FitSphere(Cap(10, -1, 0, 5), SphereFitOptions{});
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), Code::kFault);
    EXPECT_NE(std::string(e.what()).find("10 points; at least 20"), std::string::npos) << e.what();
  }
}

TEST(SphereFit, PointsOnOnePlaneAreRefused) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) pts.emplace_back(0.001 * i, 0.001 * j, 0.0);
  try {
    FitSphere(pts, SphereFitOptions{});
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), Code::kFault);
    EXPECT_NE(std::string(e.what()).find("one plane"), std::string::npos) << e.what();
  }
}

TEST(SphereFit, BadOptionsAreRefused) {
  SphereFitOptions o;
  o.outlier_sigmas = 0;
  EXPECT_FALSE(o.Check().ok());
  EXPECT_THROW(FitSphere(Cap(100, -1, 0, 6), o), Error);
}

}  // namespace
}  // namespace er
