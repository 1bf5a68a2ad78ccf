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
// lifted onto the triangle that contains it, else the closest point of the nearest such triangle
// (the gutter: it keeps every bilinear footprint of the chart whole).
// h = texel_px / (largest pixels per metre of any of the chart's triangles in any frame, over the
// cosine of its tilt from the plane).
// Row layout: [Y(N texels), Cr(B blocks), Cb(B blocks)], texels in grid raster order; 4:1:1
// blocks are the 2 x 2 texel squares (a / 2, b / 2) holding a texel, centred at (2A + 0.5,
// 2B + 0.5); with 4:4:4 a block is a texel.
// Charts are a pure function of the mesh, the model's pose table and the options, so a model
// stores none of this: synthesis rebuilds it (and checks every cell's D against it).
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
  double texel_px = 0.85;   // texel spacing in pixels at a triangle's largest projection
  double normal_dot = 0.8;  // a triangle joins a chart when its normal . the seed's >= this
  // Triangles per chart at most: larger charts share G over more texels but need more dimensions
  // (k 6.8 at 16, 8.3 at 32 on the default capture) and are partly hidden more often.
  int max_faces = 16;
  // Grid units around the chart's triangles that get texels. 1.42 keeps every bilinear square
  // whole; on the default capture 0.8 cost 0.01 of error per pixel for 17 % fewer bytes than 1.5,
  // and 0 costs 0.15 more for 25 % fewer than 0.8.
  double gutter = 0.8;
  ChromaLayout chroma = ChromaLayout::k411;
  Status Check() const;
};

struct ChartTexel {
  std::int32_t face = -1;
  float b1 = 0, b2 = 0;  // barycentrics of v1, v2 on `face`
  std::int32_t a = 0, b = 0;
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
  int a0 = 0, b0 = 0, w = 0, hgt = 0;  // grid window: a in [a0, a0 + w), b in [b0, b0 + hgt)
  std::vector<std::int32_t> texel_at;  // w x hgt, texel index or -1
  std::vector<ChartTexel> texels;
  std::vector<std::int32_t> block_of_texel;
  int ba0 = 0, bb0 = 0, bw = 0, bh = 0;  // block window, like the texels'
  std::vector<std::int32_t> block_at;  // bw x bh, block index or -1
  int blocks = 0;
  ChromaLayout chroma = ChromaLayout::k411;

  int dims() const { return static_cast<int>(texels.size()) + 2 * blocks; }
  // Grid coordinates of a surface point.
  Eigen::Vector2d Grid(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - origin;
    return {d.dot(t1) / h, d.dot(t2) / h};
  }
  // Weights of Y texels / chroma blocks at grid coordinates (u, v): Catmull-Rom bicubic where
  // all 16 texels exist, else bilinear over the ones of the 4 that exist.
  ChartWeights LumaWeights(double u, double v) const;
  ChartWeights ChromaWeights(double u, double v) const;
};

struct ChartAtlas {
  std::vector<Chart> charts;
  std::vector<std::int32_t> chart_of_face;  // -1: a face no frame sees from its front
};

ChartAtlas BuildChartAtlas(const TriMesh& mesh, std::span<const CellFrame> frames, const ChartOptions& o);

}  // namespace er
