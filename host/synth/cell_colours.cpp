#include "host/synth/cell_colours.h"

#include <algorithm>
#include <span>

#include "host/cells/parallel.h"
#include "host/cells/ycrcb.h"

namespace er {

std::vector<std::uint8_t> CellColours::CellsOfFaces(const SynthModel& m, int light_id,
                                                    const std::vector<std::int32_t>& faces) {
  const std::vector<std::int32_t>& cell_of_face = m.CellOfFace(light_id);
  std::vector<std::uint8_t> need(m.model.cells.size(), 0);
  for (std::int32_t f : faces)
    if (f >= 0 && cell_of_face[f] >= 0) need[cell_of_face[f]] = 1;
  return need;
}

CellColours::CellColours(const SynthModel& m, const CoefficientSource& coefficients, int light_id,
                         std::vector<std::uint8_t> need, int threads)
    : m_(m), cell_of_face_(m.CellOfFace(light_id)) {
  const std::size_t cells = m.model.cells.size();
  if (need.size() != cells) throw Error("CellColours: need has one entry per model cell");
  // Chart cells also need the rows their rims borrow from (need 2: a source only).
  auto chart_of = [&](std::size_t c) -> const Chart& { return m.atlas->charts[m.model.cells[c].cell_id]; };
  if (m.atlas)
    for (std::size_t c = 0; c < cells; ++c)
      if (need[c] == 1)
        for (const RimTexel& t : chart_of(c).rim)
          if (t.face >= 0 && cell_of_face_[t.face] >= 0 && !need[cell_of_face_[t.face]]) need[cell_of_face_[t.face]] = 2;
  offset_.assign(cells + 1, 0);
  for (std::size_t c = 0; c < cells; ++c)
    offset_[c + 1] = offset_[c] + (need[c] ? static_cast<std::size_t>(m.model.cells[c].basis.dims()) : 0);
  rows_.resize(offset_[cells]);
  state_.assign(cells, 0);
  ParallelFor(cells, threads, 256, [&](std::size_t c, int) {
    if (!need[c]) return;
    std::vector<float> g;
    bool approx = false;
    if (!coefficients.Row(m, c, g, approx)) return;
    const CellBasis& b = m.model.cells[c].basis;
    if (static_cast<int>(g.size()) != b.k()) throw Error("coefficient row of the wrong length");
    SynthesizeRow(b, g, std::span<float>(rows_.data() + offset_[c], b.dims()));
    state_[c] = approx ? 2 : 1;
  });

  // Chart cells: each row extended by its rim, Y then Cr then Cb (chart_atlas.h, ExtendRow).
  ext_.assign(cells + 1, 0);
  if (!m.atlas) return;
  for (std::size_t c = 0; c < cells; ++c) {
    const bool drawn = need[c] == 1 && state_[c] != 0;
    ext_[c + 1] = ext_[c] + (drawn ? static_cast<std::size_t>(chart_of(c).ext_texels() + 2 * chart_of(c).ext_blocks()) : 0);
  }
  ext_rows_.resize(ext_[cells]);
  ParallelFor(cells, threads, 64, [&](std::size_t c, int) {
    if (ext_[c + 1] == ext_[c]) return;
    const Chart& ch = chart_of(c);
    const int Y = ch.ext_texels(), C = ch.ext_blocks();
    float* y = ext_rows_.data() + ext_[c];
    const auto source = [&](std::int32_t f) -> const float* {
      const std::int32_t s = cell_of_face_[f];
      return s >= 0 && state_[s] != 0 ? rows_.data() + offset_[s] : nullptr;
    };
    ExtendRow(*m.atlas, ch, rows_.data() + offset_[c], source, y, y + Y, y + Y + C);
  });
}

void CellColours::Colour(std::int32_t f, float b1, float b2, float rgb[3], std::uint8_t& source) const {
  const int c = cell_of_face_[f];
  if (c < 0 || state_[c] == 0) {
    source = kPixelNoCell;
    rgb[0] = rgb[1] = rgb[2] = 0;
    return;
  }
  source = state_[c] == 1 ? kPixelOwnRow : kPixelApproxRow;
  float Y = 0, Cr = 0, Cb = 0;
  auto mix = [&](const auto& wy, const auto& wc, const float* y, const float* cr, const float* cb) {
    for (int i = 0; i < wy.count; ++i) Y += wy.weight[i] * y[wy.index[i]];
    for (int i = 0; i < wc.count; ++i) {
      Cr += wc.weight[i] * cr[wc.index[i]];
      Cb += wc.weight[i] * cb[wc.index[i]];
    }
  };
  if (m_.atlas) {
    const Chart& ch = m_.atlas->charts[m_.model.cells[c].cell_id];
    const Eigen::Vector3i& F = m_.mesh.faces[f];
    const Eigen::Vector3d v0 = m_.mesh.vertices[F[0]].cast<double>();
    const Eigen::Vector3d P = v0 + b1 * (m_.mesh.vertices[F[1]].cast<double>() - v0) +
                              b2 * (m_.mesh.vertices[F[2]].cast<double>() - v0);
    const Eigen::Vector2d uv = ch.Grid(P);
    const float* y = ext_rows_.data() + ext_[c];
    const int n = ch.ext_texels(), b = ch.ext_blocks();
    mix(ch.LumaWeights(uv.x(), uv.y()), ch.ChromaWeights(uv.x(), uv.y()), y, y + n, y + n + b);
  } else {
    const CellLayout& L = m_.layouts[c];
    const float* r = rows_.data() + offset_[c];
    mix(L.LumaWeights(b1, b2), L.ChromaWeights(b1, b2), r, r + L.texels(), r + L.texels() + L.blocks());
  }
  YCrCbToRgb(Y, Cr, Cb, rgb);
  for (int k = 0; k < 3; ++k) rgb[k] = std::clamp(rgb[k], 0.0f, 255.0f);
}

}  // namespace er
