#pragma once
// A synthetic organised range scan for the reconstruct tests: a lumpy object made of spheres,
// seen by a parallel-ray scanner looking along -z from +z (like Stanford's Cyberware scans), on
// a table turning about -y through `centre` (RegistrationOptions' convention:
// world_from_scan(a) turns by a0 - a about the axis).
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "common/geometry.h"
#include "common/range_scan.h"

namespace er::test {

struct Sphere {
  Eigen::Vector3d c;
  double r;
};

inline std::vector<Sphere> LumpyObject() {
  return {{{0.0, 0.0, 0.0}, 0.035},       {{0.03, 0.03, 0.01}, 0.02},
          {{0.035, 0.055, -0.005}, 0.008}, {{-0.035, -0.01, 0.015}, 0.012},
          {{0.0, -0.02, 0.033}, 0.01},     {{-0.01, 0.03, -0.025}, 0.015}};
}

// world_from_scan of the scan taken at table angle a (degrees), world = the scan at angle 0.
inline Pose3 WorldFromScan(double a_deg, const Eigen::Vector3d& centre) {
  Pose3 p = Pose3::Identity();
  p.linear() = Eigen::AngleAxisd(-a_deg * M_PI / 180.0, -Eigen::Vector3d::UnitY()).matrix();
  p.translation() = centre - p.linear() * centre;
  return p;
}

inline RangeScan ScanAt(double a_deg, const Eigen::Vector3d& centre, double noise = 0.0,
                        unsigned seed = 1) {
  const Pose3 scan_from_world = WorldFromScan(a_deg, centre).inverse();
  std::vector<Sphere> s = LumpyObject();
  for (auto& sp : s) sp.c = scan_from_world * sp.c;
  const double step = 0.001, half = 0.07;
  const int n = static_cast<int>(2 * half / step);
  RangeScan scan;
  scan.Resize(n, n);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise > 0 ? noise : 1.0);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double x = -half + (c + 0.5) * step, y = -half + (r + 0.5) * step;
      double z = -1e9;
      for (const auto& sp : s) {
        const double d2 = sp.r * sp.r - (x - sp.c.x()) * (x - sp.c.x()) -
                          (y - sp.c.y()) * (y - sp.c.y());
        if (d2 > 0) z = std::max(z, sp.c.z() + std::sqrt(d2));
      }
      const std::size_t i = scan.Index(r, c);
      if (z < -1e8) continue;
      if (noise > 0) z += gauss(rng);
      scan.points[i] = Eigen::Vector3f(float(x), float(y), float(z));
      scan.valid[i] = 1;
      // Reflectance painted on the object: bright where world x > 0.
      const Eigen::Vector3d pw = scan_from_world.inverse() * Eigen::Vector3d(x, y, z);
      scan.reflectance[i] = pw.x() > 0 ? 0.7f : 0.3f;
    }
  }
  return scan;
}

}  // namespace er::test
