#include "host/align/reprojection.h"

#include <cmath>

#include "host/align/pose_param.h"

namespace er {

double RmsReprojectionPx(const std::vector<Eigen::Vector3f>& vertices, const Pose3& a, const Pose3& b,
                         const Intrinsics& k) {
  double sum = 0;
  std::size_t n = 0;
  for (const Eigen::Vector3f& v : vertices) {
    const Vec3 p = v.cast<double>();
    const Vec3 pa = a * p, pb = b * p;
    if (pa.z() <= 1e-6 || pb.z() <= 1e-6) continue;
    sum += (k.Project(pa) - k.Project(pb)).squaredNorm();
    ++n;
  }
  return n ? std::sqrt(sum / n) : 0.0;
}

Pose3 PerturbToRms(const std::vector<Eigen::Vector3f>& vertices, const Pose3& pose, const Intrinsics& k,
                   const Vec3& centre_world, double radius, double target_px, std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Vec6 dir;
  for (int i = 0; i < 6; ++i) dir[i] = gauss(rng);
  dir.normalize();
  const Vec3 c = pose * centre_world;
  const PixelScales ps = ScalesFor(c.z(), radius, k);
  auto rms = [&](double s) { return RmsReprojectionPx(vertices, ApplyLocal(pose, c, s * dir, ps), pose, k); };
  double lo = 0, hi = target_px;
  while (rms(hi) < target_px && hi < 1e5) hi *= 2;
  double mid = 0.5 * (lo + hi);
  for (int i = 0; i < 60; ++i) {
    mid = 0.5 * (lo + hi);
    const double e = rms(mid);
    if (std::fabs(e - target_px) < 0.005 * target_px) break;
    (e < target_px ? lo : hi) = mid;
  }
  return ApplyLocal(pose, c, mid * dir, ps);
}

}  // namespace er
