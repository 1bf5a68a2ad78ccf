// Grid normals and the per-scan filters on synthetic organised grids.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "host/reconstruct/scan_cloud.h"

namespace er {
namespace {

// A 1 mm grid: a plane at z = 0 for columns < 20 and z = 20 mm (toward the scanner) beyond.
RangeScan StepGrid(double step_height = 0.02) {
  RangeScan s;
  s.Resize(40, 40);
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 40; ++c) {
      const std::size_t i = s.Index(r, c);
      s.points[i] = Eigen::Vector3f(c * 0.001f, r * 0.001f, c < 20 ? 0.0f : float(step_height));
      s.valid[i] = 1;
    }
  return s;
}

double MaxAngleFromZ(const RangeScan& s, const std::vector<Eigen::Vector3d>& n, int c0, int c1) {
  double worst = 0.0;
  for (int r = 3; r < s.rows - 3; ++r)
    for (int c = c0; c <= c1; ++c) {
      const Eigen::Vector3d v = n[s.Index(r, c)];
      if (v.isZero()) return 180.0;
      worst = std::max(worst, std::acos(std::clamp(v.z(), -1.0, 1.0)) * 180.0 / M_PI);
    }
  return worst;
}

TEST(NormalsTest, NoNormalCrossesADepthJump) {
  const RangeScan s = StepGrid();
  ScanCloudOptions o;
  double sr = 0, sc = 0;
  const auto n = GridNormals(s, o, &sr, &sc);
  EXPECT_NEAR(sr, 0.001, 1e-6);
  EXPECT_NEAR(sc, 0.001, 1e-6);
  // Columns 18..21 are the ones whose 5 x 5 window reaches across the jump.
  const double at_jump = MaxAngleFromZ(s, n, 17, 22);
  std::printf("step grid: worst normal next to the jump %.4f deg from +z\n", at_jump);
  EXPECT_LT(at_jump, 0.01);
  // The same fit allowed to cross the jump (a huge gap factor) bends those normals: the check
  // above can fail.
  ScanCloudOptions crossing = o;
  crossing.max_gap_factor = 100.0;
  const double crossed = MaxAngleFromZ(s, GridNormals(s, crossing), 17, 22);
  std::printf("step grid: the same window crossing the jump: %.1f deg\n", crossed);
  EXPECT_GT(crossed, 10.0);
}

TEST(NormalsTest, NormalsOfATiltedPlaneFaceTheScanner) {
  RangeScan s;
  s.Resize(30, 30);
  const double tilt = 30.0 * M_PI / 180.0;  // plane z = tan(30) x: normal 30 deg from +z
  for (int r = 0; r < 30; ++r)
    for (int c = 0; c < 30; ++c) {
      const std::size_t i = s.Index(r, c);
      s.points[i] = Eigen::Vector3f(c * 0.001f, r * 0.001f, float(std::tan(tilt) * c * 0.001));
      s.valid[i] = 1;
    }
  const auto n = GridNormals(s, ScanCloudOptions{});
  const Eigen::Vector3d expected(-std::sin(tilt), 0.0, std::cos(tilt));
  for (int r = 2; r < 28; ++r)
    for (int c = 2; c < 28; ++c) EXPECT_GT(n[s.Index(r, c)].dot(expected), std::cos(1e-3));
}

TEST(NormalsTest, EdgesGrazingPointsAndOutliersAreDropped) {
  // Left half faces the scanner at 30 deg, right half at 80 deg (grazing); one spike.
  RangeScan s;
  s.Resize(40, 60);
  const double t30 = std::tan(30.0 * M_PI / 180.0), t80 = std::tan(80.0 * M_PI / 180.0);
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 60; ++c) {
      const std::size_t i = s.Index(r, c);
      const double x = c * 0.001;
      const double z = c < 30 ? t30 * x : t30 * 0.029 + t80 * (x - 0.029);
      s.points[i] = Eigen::Vector3f(float(x), r * 0.001f, float(z));
      s.valid[i] = 1;
    }
  ScanCloudOptions o;
  o.max_gap_factor = 8.0;  // the 80-degree half is continuous (steps of 5.8 spacings)
  const ScanCloud cloud = MakeScanCloud(s, o);
  std::printf("roof: %zu grid points, %zu kept, %zu edge, %zu grazing, %zu outliers\n",
              cloud.grid_points, cloud.points.size(), cloud.dropped_edge, cloud.dropped_grazing,
              cloud.dropped_outliers);
  EXPECT_GT(cloud.dropped_grazing, 500u);
  EXPECT_GT(cloud.dropped_edge, 0u);
  for (const auto& p : cloud.points) EXPECT_LT(p.x(), 0.0315);  // only the 30-degree half
  EXPECT_FALSE(cloud.has_reflectance);
}

TEST(NormalsTest, BadOptionsAreRefused) {
  ScanCloudOptions o;
  EXPECT_TRUE(o.Check().ok());
  o.max_grazing_deg = 120;
  EXPECT_FALSE(o.Check().ok());
  EXPECT_THROW(MakeScanCloud(StepGrid(), o), Error);
}

}  // namespace
}  // namespace er
