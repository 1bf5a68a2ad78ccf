// The light fit on synthetic truth: white-paper samples drawn from the shading model at known
// board poses (a board turning on the table at two tilts) with noise, then fitted; a light that
// never lit the board and too few samples are refused. And the white-paper map of the board's
// printed pattern against its geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/board_spec.h"
#include "host/calibrate/light_fit.h"
#include "host/calibrate/light_samples.h"

namespace er {
namespace {

constexpr double kDeg = M_PI / 180;

// Board points and normals of a 0.375 x 0.275 m board standing near the table's centre, leant
// back by `tilt_deg`, turned by `angle_deg` about the table axis; printed face towards -y at 0.
std::vector<ShadingSample> BoardSamples(double angle_deg, double tilt_deg, const Vec3& light, double gain,
                                        double ambient, double noise, std::mt19937& rng) {
  std::normal_distribution<double> n01(0, 1);
  const Mat3 turn = Eigen::AngleAxisd(angle_deg * kDeg, Vec3::UnitZ()).toRotationMatrix();
  const Mat3 lean = Eigen::AngleAxisd(-tilt_deg * kDeg, Vec3::UnitX()).toRotationMatrix();
  const Vec3 normal = turn * lean * Vec3(0, -1, 0);
  std::vector<ShadingSample> out;
  for (double u = -0.18; u <= 0.18; u += 0.01)
    for (double v = 0.02; v <= 0.28; v += 0.01) {
      ShadingSample s;
      s.point_table = turn * (lean * Vec3(u, 0, v) + Vec3(0, 0.01, 0));
      s.normal_table = normal;
      s.value = LightModel(light, gain, ambient, s) + noise * n01(rng);
      out.push_back(s);
    }
  return out;
}

std::vector<std::vector<ShadingSample>> Sweep(const Vec3& light, double gain, double ambient, double noise) {
  std::mt19937 rng(3);
  std::vector<std::vector<ShadingSample>> views;
  for (double tilt : {20.0, 45.0})
    for (double a = -90; a <= 90; a += 15) views.push_back(BoardSamples(a, tilt, light, gain, ambient, noise, rng));
  return views;
}

TEST(LightFit, RecoversALightFromItsShadingOnTheTurningBoard) {
  const Vec3 truth(0.45, -0.55, 0.65);
  // Noise of about 1 8-bit level at mid-grey, in linear intensity.
  const auto views = Sweep(truth, 0.74, 0.048, 0.004);
  const Vec3 typed_in = truth + Vec3(0.02, 0.015, -0.02);
  const LightFit f = FitLightPosition(0, views, &typed_in, LightFitOptions{});
  EXPECT_LT((f.position_table - truth).norm(), 0.005) << f.position_table.transpose();
  EXPECT_NEAR(f.gain, 0.74, 0.02);
  EXPECT_NEAR(f.ambient, 0.048, 0.005);
  EXPECT_NEAR(f.rms, 0.004, 0.0005);
  EXPECT_EQ(f.views, 26);
  EXPECT_EQ(f.samples, static_cast<int>(26 * views[0].size()));
}

TEST(LightFit, FindsALightWithoutATypedInPosition) {
  const Vec3 truth(-0.6, -0.35, 0.45);
  const auto views = Sweep(truth, 0.5, 0.048, 0.004);
  const LightFit f = FitLightPosition(1, views, nullptr, LightFitOptions{});
  EXPECT_LT((f.position_table - truth).norm(), 0.005) << f.position_table.transpose();
}

TEST(LightFit, RefusesALightThatNeverLitTheBoard) {
  // Ambient only: the light was off (or pointed away) in every frame.
  const auto views = Sweep(Vec3(0.45, -0.55, 0.65), 0.0, 0.048, 0.004);
  const Vec3 typed_in(0.45, -0.55, 0.65);
  try {
    FitLightPosition(0, views, &typed_in, LightFitOptions{});
    FAIL() << "an unlit board was fitted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), Code::kNotFound);
    EXPECT_NE(std::string(e.what()).find("did not light the board"), std::string::npos) << e.what();
  }
}

TEST(LightFit, RefusesTooFewSamples) {
  auto views = Sweep(Vec3(0.45, -0.55, 0.65), 0.74, 0.048, 0.004);
  views.resize(2);
  try {
    FitLightPosition(0, views, nullptr, LightFitOptions{});
    FAIL() << "two views were enough";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), Code::kNotFound);
    EXPECT_NE(std::string(e.what()).find("in 2 views"), std::string::npos) << e.what();
  }
}

TEST(WhitePaper, InkDistancesFollowThePattern) {
  BoardSpec b;  // 7 x 5 squares of 30 mm, 22 mm markers; the top-left square is black
  const WhitePaper paper(b, 8);
  const double s = b.square_m(), gap = (b.square_mm - b.marker_mm) * 1e-3 / 2;  // paper around a marker
  const double texel = 1e-3 / 8;
  EXPECT_EQ(paper.InkDistanceM(0.5 * s, 0.5 * s), 0.0) << "a black square";
  EXPECT_EQ(paper.InkDistanceM(-0.001, 0.5 * s), 0.0) << "off the pattern";
  EXPECT_EQ(paper.InkDistanceM(s + gap + 0.001, 0.5 * s), 0.0) << "the black border of square (1, 0)'s marker";
  // Square (1, 1) is black, (1, 0) white: below the marker of (1, 0), halfway to the black square.
  EXPECT_NEAR(paper.InkDistanceM(1.5 * s, s - gap / 2), gap / 2, 2 * texel);
  // Beside the black square (0, 0), in the white square (1, 0)'s paper strip left of its marker.
  EXPECT_NEAR(paper.InkDistanceM(s + gap / 2, 0.5 * s), gap / 2, 2 * texel);
}

}  // namespace
}  // namespace er
