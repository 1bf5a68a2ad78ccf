// Range images: one ray per grid cell from the scanner, kept where the surface faces the
// scanner within 80 degrees (steeper returns are too weak for a laser triangulation scanner),
// with Gaussian noise along the ray that grows with range squared, as triangulation error does.
#ifdef ER_HAVE_EMBREE
#include <algorithm>
#include <cmath>
#include <limits>

#include "hal/sim/renderer.h"

namespace er::hal::sim {

RangeScan ScanRangeImage(const SceneView& view, const Pose3& scanner_from_world, const Intrinsics& grid,
                         double noise_m_at_1m, std::uint64_t seed) {
  static const float kMinCosIncidence = static_cast<float>(std::cos(80.0 * M_PI / 180.0));
  RangeScan scan;
  scan.Resize(grid.height, grid.width);
  const Pose3 world_from_scanner = scanner_from_world.inverse();
  const Eigen::Matrix3f r_ws = world_from_scanner.linear().cast<float>();
  const Eigen::Vector3f org = world_from_scanner.translation().cast<float>();
  const float inf = std::numeric_limits<float>::infinity();
  ParallelRows(grid.height, [&](int r) {
    for (int c = 0; c < grid.width; ++c) {
      const std::size_t i = scan.Index(r, c);
      scan.valid[i] = 0;
      scan.reflectance[i] = 0;
      scan.points[i].setZero();
      const Eigen::Vector3f dir_s = grid.Unproject(c + 0.5, r + 0.5).cast<float>().normalized();
      const Eigen::Vector3f dir = r_ws * dir_s;
      const er::RayHit hit = view.caster.Intersect(org, dir, 0, inf);
      if (!hit.hit) continue;
      if (std::fabs(view.face_normals[hit.face].dot(dir)) < kMinCosIncidence) continue;
      const Eigen::Vector3f p = org + hit.t * dir;
      CellRng rng(seed, i);
      const double range = hit.t + noise_m_at_1m * double(hit.t) * hit.t * rng.Gaussian();
      scan.points[i] = dir_s * static_cast<float>(range);
      scan.reflectance[i] = std::clamp(Luminance(view.texture.AlbedoAt(hit.face, hit.b1, hit.b2, p)), 0.0f, 1.0f);
      scan.valid[i] = 1;
    }
  });
  return scan;
}

}  // namespace er::hal::sim
#endif  // ER_HAVE_EMBREE
