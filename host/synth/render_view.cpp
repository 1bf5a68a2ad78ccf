#include "host/synth/render_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/srgb.h"
#include "host/cells/parallel.h"
#include "host/synth/cell_colours.h"

namespace er {

bool CapturedPoseCoefficients::Row(const SynthModel& m, std::size_t cell, std::vector<float>& g,
                                   bool& approximate) const {
  const ModelCell& c = m.model.cells[cell];
  const int k = c.basis.k();
  if (c.poses.empty()) return false;
  std::size_t row = c.poses.size();
  for (std::size_t r = 0; r < c.poses.size(); ++r)
    if (c.poses[r] == pose_) row = r;
  approximate = row == c.poses.size();
  if (approximate) {
    const double want = m.meta.poses.at(pose_).table_angle_deg;
    double best = 1e30;
    for (std::size_t r = 0; r < c.poses.size(); ++r) {
      double d = std::fmod(std::abs(m.meta.poses.at(c.poses[r]).table_angle_deg - want), 360.0);
      d = std::min(d, 360.0 - d);
      if (d < best) best = d, row = r;
    }
  }
  g.resize(k);
  for (int i = 0; i < k; ++i) g[i] = c.basis.G(static_cast<Eigen::Index>(row), i);
  return true;
}

SynthImage RenderView(const SynthModel& m, const Pose3& cam_from_world, const Intrinsics& K,
                      const CoefficientSource& coefficients, const RenderOptions& options) {
  const int threads = options.threads;
  const std::vector<std::int32_t>& cell_of_face = m.CellOfFace(options.light_id);  // throws on an unknown light
  const int W = K.width, H = K.height;
  const std::size_t P = static_cast<std::size_t>(W) * H;
  SynthImage out;
  out.rgb.width = W;
  out.rgb.height = H;
  out.rgb.data.assign(P * 3, 0);
  out.alpha.assign(P, 0);
  out.source.assign(P, kPixelBackground);

  // 1. Which triangle, where, for every pixel.
  std::vector<std::int32_t> face(P, -1);
  std::vector<float> bary(P * 2, 0.0f);
  const Eigen::Matrix3d world_from_cam = cam_from_world.linear().transpose();
  const Eigen::Vector3f C = cam_from_world.inverse().translation().cast<float>();
  ParallelFor(static_cast<std::size_t>(H), threads, 4, [&](std::size_t y, int) {
    for (int x = 0; x < W; ++x) {
      const Eigen::Vector3f d =
          (world_from_cam * K.Unproject(x + 0.5, static_cast<double>(y) + 0.5)).normalized().cast<float>();
      const RayHit h = m.caster->Intersect(C, d, 0.0f, std::numeric_limits<float>::infinity());
      if (!h.hit) continue;
      const std::size_t p = y * W + x;
      face[p] = h.face;
      bary[2 * p] = h.b1;
      bary[2 * p + 1] = h.b2;
    }
  });

  // 1b. Silhouette pixels: sub-pixel rays.
  const int ss = std::max(1, options.edge_supersample);
  std::vector<std::size_t> edge_pixels;
  if (ss > 1) {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const bool hit = face[static_cast<std::size_t>(y) * W + x] >= 0;
        bool edge = false;
        for (int dy = -1; dy <= 1 && !edge; ++dy)
          for (int dx = -1; dx <= 1 && !edge; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
            edge = (face[static_cast<std::size_t>(yy) * W + xx] >= 0) != hit;
          }
        if (edge) edge_pixels.push_back(static_cast<std::size_t>(y) * W + x);
      }
  }
  const std::size_t S2 = static_cast<std::size_t>(ss) * ss;
  std::vector<std::int32_t> sub_face(edge_pixels.size() * S2, -1);
  std::vector<float> sub_bary(edge_pixels.size() * S2 * 2, 0.0f);
  ParallelFor(edge_pixels.size(), threads, 64, [&](std::size_t e, int) {
    const std::size_t p = edge_pixels[e];
    const double x = static_cast<double>(p % W), y = static_cast<double>(p / W);
    for (int sy = 0; sy < ss; ++sy)
      for (int sx = 0; sx < ss; ++sx) {
        const Eigen::Vector3f d =
            (world_from_cam * K.Unproject(x + (sx + 0.5) / ss, y + (sy + 0.5) / ss)).normalized().cast<float>();
        const RayHit h = m.caster->Intersect(C, d, 0.0f, std::numeric_limits<float>::infinity());
        if (!h.hit) continue;
        const std::size_t q = e * S2 + static_cast<std::size_t>(sy) * ss + sx;
        sub_face[q] = h.face;
        sub_bary[2 * q] = h.b1;
        sub_bary[2 * q + 1] = h.b2;
      }
  });

  // 2. The synthesised row of every cell in view (Eq. 15), once per cell.
  std::vector<std::uint8_t> need = CellColours::CellsOfFaces(m, options.light_id, face);
  for (std::int32_t f : sub_face)
    if (f >= 0 && cell_of_face[f] >= 0) need[cell_of_face[f]] = 1;
  const CellColours cells(m, coefficients, options.light_id, std::move(need), threads);

  // 3. Texel lookup and colour.
  ParallelFor(static_cast<std::size_t>(H), threads, 4, [&](std::size_t y, int) {
    for (int x = 0; x < W; ++x) {
      const std::size_t p = y * W + x;
      if (face[p] < 0) continue;
      out.alpha[p] = 255;
      float rgb[3];
      cells.Colour(face[p], bary[2 * p], bary[2 * p + 1], rgb, out.source[p]);
      std::uint8_t* o = out.rgb.At(x, static_cast<int>(y));
      for (int k = 0; k < 3; ++k) o[k] = static_cast<std::uint8_t>(std::lround(rgb[k]));
    }
  });
  ParallelFor(edge_pixels.size(), threads, 64, [&](std::size_t e, int) {
    const std::size_t p = edge_pixels[e];
    float sum[3] = {0, 0, 0};
    int hits = 0;
    std::uint8_t source = kPixelBackground;
    for (std::size_t q = e * S2; q < (e + 1) * S2; ++q) {
      if (sub_face[q] < 0) continue;
      float rgb[3];
      std::uint8_t src = kPixelBackground;
      cells.Colour(sub_face[q], sub_bary[2 * q], sub_bary[2 * q + 1], rgb, src);
      source = std::max(source, src);
      for (int k = 0; k < 3; ++k) sum[k] += SrgbToLinear255(rgb[k]);
      ++hits;
    }
    out.alpha[p] = static_cast<std::uint8_t>(std::lround(255.0 * hits / static_cast<double>(S2)));
    out.source[p] = source;
    std::uint8_t* o = out.rgb.At(static_cast<int>(p % W), static_cast<int>(p / W));
    for (int k = 0; k < 3; ++k)
      o[k] = static_cast<std::uint8_t>(std::lround(std::clamp(LinearToSrgb255(sum[k] / static_cast<float>(S2)), 0.0f, 255.0f)));
  });
  return out;
}

}  // namespace er
