#pragma once
// Chart cells (`--cell-size chart`): one cell per chart of neighbouring triangles whose normals
// lie within a cone, with one square texel grid laid on the chart's plane and shared across its
// triangles' edges, so a texel filter can reach across them (one cell per triangle cannot; see
// docs/cells.md, "Why the last two targets are out of reach").
//
// Chart c: plane frame (origin, t1, t2 orthonormal, normal t1 x t2) and texel spacing h (metres);
// a surface point P sits at grid coordinates (u, v) = ((P - origin).t1 / h, (P - origin).t2 / h),
// and texel (a, b) at grid point (a, b). A texel belongs to the chart when its grid point lies
// within `gutter` grid units of one of the chart's triangles; its surface point is the grid point
// lifted onto the triangle that contains it, else the closest point of the nearest such triangle.
// Around the stored texels lies the rim (`rim` grid units): synthesis reads each rim texel on the
// neighbouring chart, so a filter at a chart's edge stays whole and the strip along an edge
// between two charts is stored once, not in both (the default: gutter 0, rim 2).
// h = texel_px / (largest pixels per metre of any of the chart's triangles in any frame, over the
// cosine of its tilt from the plane).
// Row layout: [Y(N texels), Cr(B blocks), Cb(B blocks)], texels in grid raster order; 4:1:1
// blocks are the 2 x 2 texel squares (a / 2, b / 2) holding a texel, centred at (2A + 0.5,
// 2B + 0.5); with 4:4:4 a block is a texel.
// Charts are a pure function of the mesh, the model's pose table and the options, so a model
// stores none of this: synthesis rebuilds it (and checks every cell's D against it).
#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "common/mesh.h"
#include "host/cells/cell_frames.h"
#include "host/cells/cell_layout.h"

namespace er {

struct ChartOptions {
  double texel_px = 0.8;    // texel spacing in pixels at a triangle's largest projection
  double normal_dot = 0.8;  // a triangle joins a chart when its normal . the seed's >= this
  // Triangles per chart at most: larger charts share G over more texels but need more dimensions
  // (k 6.8 at 16, 8.3 at 32 on the default capture) and are partly hidden more often.
  int max_faces = 16;
  // Grid units around the chart's triangles that get stored texels. On the default capture
  // (texels of 0.85 px): without a rim, 0.8 cost 0.01 of error per pixel for 17 % fewer bytes than
  // 1.5, and 0 cost 0.15 more for 25 % fewer than 0.8. With the rim, 0 costs 0.06 more than 0.8
  // for those 25 %: the strip along every edge between two charts is no longer stored twice.
  double gutter = 0.0;
  // Grid units beyond the stored texels whose values synthesis borrows from the neighbouring
  // chart at the same surface point, so a filter at a chart's rim stays whole (0: none; 2 keeps
  // every bicubic footprint whole). Costs no bytes: a model records it, and synthesis regrows it.
  double rim = 2.0;
  ChromaLayout chroma = ChromaLayout::k411;
  Status Check() const;
};

struct ChartTexel {
  std::int32_t face = -1;
  float b1 = 0, b2 = 0;  // barycentrics of v1, v2 on `face`
  std::int32_t a = 0, b = 0;
};

// A texel synthesis adds around a chart's stored ones (ChartOptions::rim). Its value is the
// stored field of the chart that textures `face`, at `point` (the surface point nearest the grid
// point); when that chart has no row at a pose, or `face` is -1 (no neighbour near enough), the
// chart's own nearest stored texel's.
struct RimTexel {
  std::int32_t a = 0, b = 0;
  std::int32_t face = -1;
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  std::int32_t nearest = 0;  // the chart's own stored texel nearest the grid point
  std::int32_t block = -1;   // its rim chroma block, -1 when its 2 x 2 block holds a stored texel
};

// Up to 16 texels (cubic) or 4 (bilinear, at the chart's border) and their weights.
struct ChartWeights {
  int count = 0;
  std::array<std::int32_t, 16> index{};
  std::array<float, 16> weight{};
};

struct Chart {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero(), t1 = Eigen::Vector3d::UnitX(), t2 = Eigen::Vector3d::UnitY();
  double h = 1;                        // metres per texel
  std::vector<std::int32_t> faces;     // its triangles, in the order the chart grew
  int a0 = 0, b0 = 0, w = 0, hgt = 0;  // grid window: a in [a0, a0 + w), b in [b0, b0 + hgt)
  std::vector<std::int32_t> texel_at;  // w x hgt, texel index or -1
  std::vector<ChartTexel> texels;
  std::vector<std::int32_t> block_of_texel;
  int ba0 = 0, bb0 = 0, bw = 0, bh = 0;  // block window, like the texels'
  std::vector<std::int32_t> block_at;  // bw x bh, block index or -1
  int blocks = 0;
  ChromaLayout chroma = ChromaLayout::k411;
  // Synthesis only: texel_at holds N + r for rim texel r, block_at blocks + q for rim block q.
  std::vector<RimTexel> rim;
  int rim_blocks = 0;

  // The stored row's length (the rim is not stored).
  int dims() const { return static_cast<int>(texels.size()) + 2 * blocks; }
  // The row extended by the rim (ExtendRow): Y[ext_texels()], Cr[ext_blocks()], Cb[ext_blocks()].
  int ext_texels() const { return static_cast<int>(texels.size() + rim.size()); }
  int ext_blocks() const { return blocks + rim_blocks; }
  // Grid coordinates of a surface point.
  Eigen::Vector2d Grid(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - origin;
    return {d.dot(t1) / h, d.dot(t2) / h};
  }
  // Weights of Y texels / chroma blocks at grid coordinates (u, v): Catmull-Rom bicubic where
  // all 16 texels exist, else bilinear over the ones of the 4 that exist.
  // Indices run over the stored texels then the rim (ExtendRow's layout).
  ChartWeights LumaWeights(double u, double v) const;
  ChartWeights ChromaWeights(double u, double v) const;
  // The same over the stored texels / blocks alone.
  ChartWeights StoredLumaWeights(double u, double v) const;
  ChartWeights StoredChromaWeights(double u, double v) const;
};

struct ChartAtlas {
  std::vector<Chart> charts;
  std::vector<std::int32_t> chart_of_face;  // -1: a face no frame sees from its front
};

ChartAtlas BuildChartAtlas(const TriMesh& mesh, std::span<const CellFrame> frames, const ChartOptions& o);

// The synthesised row of chart `c` (`row`, its stored layout) extended by its rim: y holds N + R
// Y values, cr and cb B + rim_blocks values each, in LumaWeights' / ChromaWeights' index order.
// source(face) is the synthesised row of the chart that textures `face` at this pose, or null.
template <class Source>
void ExtendRow(const ChartAtlas& atlas, const Chart& c, const float* row, const Source& source, float* y, float* cr,
               float* cb);

template <class Source>
void ExtendRow(const ChartAtlas& atlas, const Chart& c, const float* row, const Source& source, float* y, float* cr,
               float* cb) {
  const int N = static_cast<int>(c.texels.size()), B = c.blocks;
  std::copy(row, row + N, y);
  std::copy(row + N, row + N + B, cr);
  std::copy(row + N + B, row + N + 2 * B, cb);
  std::fill(cr + B, cr + B + c.rim_blocks, 0.0f);
  std::fill(cb + B, cb + B + c.rim_blocks, 0.0f);
  std::vector<int> in_block(static_cast<std::size_t>(c.rim_blocks), 0);
  for (std::size_t r = 0; r < c.rim.size(); ++r) {
    const RimTexel& t = c.rim[r];
    const int own_block = c.block_of_texel[t.nearest];
    float vy = row[t.nearest], vr = row[N + own_block], vb = row[N + B + own_block];
    const float* src = t.face >= 0 ? source(t.face) : nullptr;
    if (src) {
      const Chart& from = atlas.charts[atlas.chart_of_face[t.face]];
      const int n = static_cast<int>(from.texels.size()), b = from.blocks;
      const Eigen::Vector2d g = from.Grid(t.point.cast<double>());
      const ChartWeights wy = from.StoredLumaWeights(g.x(), g.y());
      const ChartWeights wc = from.StoredChromaWeights(g.x(), g.y());
      if (wy.count > 0 && wc.count > 0) {
        vy = vr = vb = 0;
        for (int i = 0; i < wy.count; ++i) vy += wy.weight[i] * src[wy.index[i]];
        for (int i = 0; i < wc.count; ++i)
          vr += wc.weight[i] * src[n + wc.index[i]], vb += wc.weight[i] * src[n + b + wc.index[i]];
      }
    }
    y[N + r] = vy;
    if (t.block < 0) continue;
    cr[B + t.block] += vr;
    cb[B + t.block] += vb;
    ++in_block[t.block];
  }
  for (int q = 0; q < c.rim_blocks; ++q)
    if (in_block[q] > 0) cr[B + q] /= static_cast<float>(in_block[q]), cb[B + q] /= static_cast<float>(in_block[q]);
}

}  // namespace er
