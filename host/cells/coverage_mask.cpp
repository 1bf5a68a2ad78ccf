#include "host/cells/coverage_mask.h"

#include <algorithm>
#include <limits>

#include "host/cells/parallel.h"

namespace er {

std::vector<float> CoverageMask(const RayCaster& caster, const CellFrame& frame, int subsamples, int threads) {
  const Intrinsics& K = frame.intrinsics;
  const int W = K.width, H = K.height;
  const Eigen::Matrix3d world_from_cam = frame.cam_from_world.linear().transpose();
  const Eigen::Vector3f C = frame.cam_from_world.inverse().translation().cast<float>();
  auto hits = [&](double u, double v) {
    const Eigen::Vector3f d = (world_from_cam * K.Unproject(u, v)).normalized().cast<float>();
    return caster.Intersect(C, d, 0.0f, std::numeric_limits<float>::infinity()).hit;
  };
  std::vector<std::uint8_t> centre(static_cast<std::size_t>(W) * H, 0);
  ParallelFor(static_cast<std::size_t>(H), threads, 4, [&](std::size_t y, int) {
    for (int x = 0; x < W; ++x) centre[y * W + x] = hits(x + 0.5, static_cast<double>(y) + 0.5);
  });
  std::vector<float> cover(centre.size());
  const int ss = std::max(1, subsamples);
  ParallelFor(static_cast<std::size_t>(H), threads, 4, [&](std::size_t yy, int) {
    const int y = static_cast<int>(yy);
    for (int x = 0; x < W; ++x) {
      const bool hit = centre[static_cast<std::size_t>(y) * W + x];
      bool edge = false;
      for (int dy = -1; dy <= 1 && !edge; ++dy)
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int xn = x + dx, yn = y + dy;
          if (xn >= 0 && yn >= 0 && xn < W && yn < H) edge = centre[static_cast<std::size_t>(yn) * W + xn] != hit;
        }
      float c = hit ? 1.0f : 0.0f;
      if (edge && ss > 1) {
        int n = 0;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) n += hits(x + (sx + 0.5) / ss, y + (sy + 0.5) / ss);
        c = static_cast<float>(n) / static_cast<float>(ss * ss);
      }
      cover[static_cast<std::size_t>(y) * W + x] = c;
    }
  });
  return cover;
}

}  // namespace er
