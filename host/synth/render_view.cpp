#include "host/synth/render_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/srgb.h"
#include "host/cells/parallel.h"
#include "host/cells/ycrcb.h"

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
  const std::size_t cells = m.model.cells.size();
  std::vector<std::uint8_t> need(cells, 0);
  for (std::size_t p = 0; p < P; ++p)
    if (face[p] >= 0 && cell_of_face[face[p]] >= 0) need[cell_of_face[face[p]]] = 1;
  for (std::int32_t f : sub_face)
    if (f >= 0 && cell_of_face[f] >= 0) need[cell_of_face[f]] = 1;
  // Chart cells also need the rows their rims borrow from (need 2: a source only).
  auto chart_of = [&](std::size_t c) -> const Chart& { return m.atlas->charts[m.model.cells[c].cell_id]; };
  if (m.atlas)
    for (std::size_t c = 0; c < cells; ++c)
      if (need[c] == 1)
        for (const RimTexel& t : chart_of(c).rim)
          if (t.face >= 0 && cell_of_face[t.face] >= 0 && !need[cell_of_face[t.face]]) need[cell_of_face[t.face]] = 2;
  std::vector<std::size_t> offset(cells + 1, 0);
  for (std::size_t c = 0; c < cells; ++c)
    offset[c + 1] = offset[c] + (need[c] ? static_cast<std::size_t>(m.model.cells[c].basis.dims()) : 0);
  std::vector<float> rows(offset[cells]);
  std::vector<std::uint8_t> state(cells, 0);  // 0 none, 1 own, 2 approximate
  ParallelFor(cells, threads, 256, [&](std::size_t c, int) {
    if (!need[c]) return;
    std::vector<float> g;
    bool approx = false;
    if (!coefficients.Row(m, c, g, approx)) return;
    const CellBasis& b = m.model.cells[c].basis;
    if (static_cast<int>(g.size()) != b.k()) throw Error("coefficient row of the wrong length");
    SynthesizeRow(b, g, std::span<float>(rows.data() + offset[c], b.dims()));
    state[c] = approx ? 2 : 1;
  });

  // 2b. Chart cells: each row extended by its rim, Y then Cr then Cb (chart_atlas.h, ExtendRow).
  std::vector<std::size_t> ext(cells + 1, 0);
  if (m.atlas)
    for (std::size_t c = 0; c < cells; ++c) {
      const bool drawn = need[c] == 1 && state[c] != 0;
      ext[c + 1] = ext[c] + (drawn ? static_cast<std::size_t>(chart_of(c).ext_texels() + 2 * chart_of(c).ext_blocks()) : 0);
    }
  std::vector<float> ext_rows(ext[cells]);
  if (m.atlas)
    ParallelFor(cells, threads, 64, [&](std::size_t c, int) {
      if (ext[c + 1] == ext[c]) return;
      const Chart& ch = chart_of(c);
      const int Y = ch.ext_texels(), C = ch.ext_blocks();
      float* y = ext_rows.data() + ext[c];
      const auto source = [&](std::int32_t f) -> const float* {
        const std::int32_t s = cell_of_face[f];
        return s >= 0 && state[s] != 0 ? rows.data() + offset[s] : nullptr;
      };
      ExtendRow(*m.atlas, ch, rows.data() + offset[c], source, y, y + Y, y + Y + C);
    });

  // 3. Texel lookup and colour.
  // Colour (0..255 RGB) at a hit; false when the cell has no coefficients.
  auto colour = [&](std::int32_t f, float b1, float b2, float rgb[3], std::uint8_t& source) {
    const int c = cell_of_face[f];
    if (c < 0 || state[c] == 0) {
      source = kPixelNoCell;
      rgb[0] = rgb[1] = rgb[2] = 0;
      return;
    }
    source = state[c] == 1 ? kPixelOwnRow : kPixelApproxRow;
    float Y = 0, Cr = 0, Cb = 0;
    auto mix = [&](const auto& wy, const auto& wc, const float* y, const float* cr, const float* cb) {
      for (int i = 0; i < wy.count; ++i) Y += wy.weight[i] * y[wy.index[i]];
      for (int i = 0; i < wc.count; ++i) {
        Cr += wc.weight[i] * cr[wc.index[i]];
        Cb += wc.weight[i] * cb[wc.index[i]];
      }
    };
    if (m.atlas) {
      const Chart& ch = chart_of(c);
      const Eigen::Vector3i& F = m.mesh.faces[f];
      const Eigen::Vector3d v0 = m.mesh.vertices[F[0]].cast<double>();
      const Eigen::Vector3d P = v0 + b1 * (m.mesh.vertices[F[1]].cast<double>() - v0) +
                                b2 * (m.mesh.vertices[F[2]].cast<double>() - v0);
      const Eigen::Vector2d uv = ch.Grid(P);
      const float* y = ext_rows.data() + ext[c];
      const int n = ch.ext_texels(), b = ch.ext_blocks();
      mix(ch.LumaWeights(uv.x(), uv.y()), ch.ChromaWeights(uv.x(), uv.y()), y, y + n, y + n + b);
    } else {
      const CellLayout& L = m.layouts[c];
      const float* r = rows.data() + offset[c];
      mix(L.LumaWeights(b1, b2), L.ChromaWeights(b1, b2), r, r + L.texels(), r + L.texels() + L.blocks());
    }
    YCrCbToRgb(Y, Cr, Cb, rgb);
    for (int k = 0; k < 3; ++k) rgb[k] = std::clamp(rgb[k], 0.0f, 255.0f);
  };
  ParallelFor(static_cast<std::size_t>(H), threads, 4, [&](std::size_t y, int) {
    for (int x = 0; x < W; ++x) {
      const std::size_t p = y * W + x;
      if (face[p] < 0) continue;
      out.alpha[p] = 255;
      float rgb[3];
      colour(face[p], bary[2 * p], bary[2 * p + 1], rgb, out.source[p]);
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
      colour(sub_face[q], sub_bary[2 * q], sub_bary[2 * q + 1], rgb, src);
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
