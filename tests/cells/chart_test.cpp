// Chart cells (host/cells/chart_atlas.h) on the small simulated capture's true mesh and poses:
// the atlas's geometry, its interpolation weights, and synthesis from a chart-cell model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "host/cells/cell_builder.h"
#include "host/cells/chart_atlas.h"
#include "host/eigen/model_file.h"
#include "host/synth/compress_job.h"
#include "host/synth/synth_model.h"
#include "sim_capture.h"

namespace er {
namespace {

Eigen::Vector3d PointOf(const TriMesh& m, const ChartTexel& t) {
  const Eigen::Vector3i& f = m.faces[t.face];
  const Eigen::Vector3d v0 = m.vertices[f[0]].cast<double>();
  return v0 + t.b1 * (m.vertices[f[1]].cast<double>() - v0) + t.b2 * (m.vertices[f[2]].cast<double>() - v0);
}

Eigen::Vector3d Normal(const TriMesh& m, int face) {
  const Eigen::Vector3i& f = m.faces[face];
  const Eigen::Vector3d v0 = m.vertices[f[0]].cast<double>();
  return (m.vertices[f[1]].cast<double>() - v0).cross(m.vertices[f[2]].cast<double>() - v0).normalized();
}

// With a stored gutter (the default has none, and a rim instead), so the gutter texels are checked.
ChartOptions GutterOptions() {
  ChartOptions o;
  o.gutter = 0.8;
  return o;
}

const ChartAtlas& Atlas() {
  static const ChartAtlas atlas = [&] {
    const test::SimCapture& c = test::SmallSimCapture();
    return BuildChartAtlas(c.scene->Mesh(), c.frames, GutterOptions());
  }();
  return atlas;
}

TEST(ChartAtlas, EveryTexelLiesOnAFaceOfItsChartAndAtItsGridPoint) {
  const test::SimCapture& c = test::SmallSimCapture();
  const TriMesh& mesh = c.scene->Mesh();
  const ChartOptions o = GutterOptions();
  const ChartAtlas& atlas = Atlas();
  const std::vector<float> ppm = MeasureTriangles(mesh, c.frames).max_px_per_m;
  ASSERT_EQ(atlas.chart_of_face.size(), mesh.faces.size());
  std::size_t seen = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    EXPECT_EQ(atlas.chart_of_face[f] >= 0, ppm[f] > 0) << f;  // every face a frame sees, and only those
    seen += ppm[f] > 0;
  }
  ASSERT_GT(atlas.charts.size(), 20u);
  EXPECT_LT(atlas.charts.size(), seen / 4);  // charts of several triangles
  std::size_t inside = 0, gutter = 0;
  for (std::size_t ci = 0; ci < atlas.charts.size(); ++ci) {
    const Chart& ch = atlas.charts[ci];
    ASSERT_FALSE(ch.texels.empty());
    EXPECT_NEAR(ch.t1.dot(ch.t2), 0.0, 1e-9);
    for (std::size_t t = 0; t < ch.texels.size(); ++t) {
      const ChartTexel& tx = ch.texels[t];
      ASSERT_EQ(atlas.chart_of_face[tx.face], static_cast<std::int32_t>(ci));
      // Members face within the cone of the chart's plane.
      EXPECT_GE(Normal(mesh, tx.face).dot(ch.t1.cross(ch.t2)), o.normal_dot - 1e-6);
      ASSERT_EQ(ch.texel_at[static_cast<std::size_t>(tx.b - ch.b0) * ch.w + (tx.a - ch.a0)], static_cast<std::int32_t>(t));
      const Eigen::Vector2d g = ch.Grid(PointOf(mesh, tx));
      const double d = (g - Eigen::Vector2d(tx.a, tx.b)).norm();
      if (d < 1e-3) {
        ++inside;
      } else {
        ++gutter;
        EXPECT_LE(d, o.gutter + 1e-3);  // the closest point of a member within the gutter
      }
    }
    // Blocks: every texel in one, every block holding a texel.
    std::vector<int> count(ch.blocks, 0);
    for (std::int32_t b : ch.block_of_texel) ++count[b];
    for (int n : count) EXPECT_GT(n, 0);
  }
  EXPECT_GT(inside, (inside + gutter) / 3);
}

// Bilinear and Catmull-Rom weights reproduce a linear function of the grid coordinates: at a
// point of any member face, across its triangles' edges. Finer texels and larger charts than the
// defaults, so that most points are far enough inside a chart for the cubic.
TEST(ChartAtlas, WeightsReproduceALinearFunctionAcrossTriangleEdges) {
  const test::SimCapture& c = test::SmallSimCapture();
  const TriMesh& mesh = c.scene->Mesh();
  ChartOptions o;
  o.texel_px = 0.3;
  o.max_faces = 64;
  const ChartAtlas atlas = BuildChartAtlas(mesh, c.frames, o);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  std::size_t cubic = 0, points = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); f += 7) {
    if (atlas.chart_of_face[f] < 0) continue;
    const Chart& ch = atlas.charts[atlas.chart_of_face[f]];
    // Over the stored texels and the rim (LumaWeights' index order).
    std::vector<double> y(ch.texels.size() + ch.rim.size());
    for (std::size_t t = 0; t < ch.texels.size(); ++t) y[t] = 3.0 * ch.texels[t].a - 2.0 * ch.texels[t].b + 7.0;
    for (std::size_t r = 0; r < ch.rim.size(); ++r)
      y[ch.texels.size() + r] = 3.0 * ch.rim[r].a - 2.0 * ch.rim[r].b + 7.0;
    double b1 = U(rng), b2 = U(rng);
    if (b1 + b2 > 1) b1 = 1 - b1, b2 = 1 - b2;
    const ChartTexel at{static_cast<std::int32_t>(f), static_cast<float>(b1), static_cast<float>(b2), 0, 0};
    const Eigen::Vector2d g = ch.Grid(PointOf(mesh, at));
    const ChartWeights w = ch.LumaWeights(g.x(), g.y());
    ASSERT_GT(w.count, 0);
    double sum = 0, value = 0;
    for (int i = 0; i < w.count; ++i) sum += w.weight[i], value += w.weight[i] * y[w.index[i]];
    EXPECT_NEAR(sum, 1.0, 1e-5);
    if (w.count >= 4) {
      EXPECT_NEAR(value, 3.0 * g.x() - 2.0 * g.y() + 7.0, 1e-3) << "face " << f;
    }
    cubic += w.count == 16;
    ++points;
    const ChartWeights wc = ch.ChromaWeights(g.x(), g.y());
    ASSERT_GT(wc.count, 0);
    double csum = 0;
    for (int i = 0; i < wc.count; ++i) {
      csum += wc.weight[i];
      EXPECT_LT(wc.index[i], ch.blocks + ch.rim_blocks);
    }
    EXPECT_NEAR(csum, 1.0, 1e-5);
  }
  ASSERT_GT(points, 500u);
  EXPECT_GT(cubic, points / 3);
}

// The rim (ChartOptions::rim): grid points around a chart that hold no stored texel, each read on
// the nearest face of a neighbouring chart. It adds nothing to what is stored.
TEST(ChartAtlas, RimTexelsReadANeighbourChartNearTheirGridPoint) {
  const test::SimCapture& c = test::SmallSimCapture();
  const TriMesh& mesh = c.scene->Mesh();
  ChartOptions bare, o;
  bare.gutter = o.gutter = 0;
  bare.rim = 0;
  o.rim = 2;
  const ChartAtlas plain = BuildChartAtlas(mesh, c.frames, bare);
  const ChartAtlas atlas = BuildChartAtlas(mesh, c.frames, o);
  ASSERT_EQ(plain.charts.size(), atlas.charts.size());
  std::size_t rims = 0, borrowed = 0;
  for (std::size_t ci = 0; ci < atlas.charts.size(); ++ci) {
    const Chart& ch = atlas.charts[ci];
    const Chart& p = plain.charts[ci];
    ASSERT_EQ(ch.dims(), p.dims());
    ASSERT_EQ(ch.texels.size(), p.texels.size());
    for (std::size_t t = 0; t < ch.texels.size(); ++t) {
      EXPECT_EQ(ch.texels[t].a, p.texels[t].a);
      EXPECT_EQ(ch.texels[t].b, p.texels[t].b);
      EXPECT_EQ(ch.block_of_texel[t], p.block_of_texel[t]);
    }
    const int N = static_cast<int>(ch.texels.size());
    for (std::size_t r = 0; r < ch.rim.size(); ++r) {
      const RimTexel& t = ch.rim[r];
      ++rims;
      ASSERT_EQ(ch.texel_at[static_cast<std::size_t>(t.b - ch.b0) * ch.w + (t.a - ch.a0)], N + static_cast<int>(r));
      // Its own nearest stored texel, by grid distance.
      double best = 1e300;
      for (const ChartTexel& s : ch.texels) best = std::min(best, std::hypot(s.a - t.a, s.b - t.b));
      EXPECT_NEAR(std::hypot(ch.texels[t.nearest].a - t.a, ch.texels[t.nearest].b - t.b), best, 1e-9);
      const int bx = (t.a >= 0 ? t.a / 2 : -((-t.a + 1) / 2)) - ch.ba0, by = (t.b >= 0 ? t.b / 2 : -((-t.b + 1) / 2)) - ch.bb0;
      const std::int32_t blk = ch.block_at[static_cast<std::size_t>(by) * ch.bw + bx];
      EXPECT_EQ(blk, t.block < 0 ? blk : ch.blocks + t.block);
      EXPECT_EQ(blk < ch.blocks, t.block < 0);
      if (t.face < 0) continue;
      ++borrowed;
      ASSERT_GE(atlas.chart_of_face[t.face], 0);
      EXPECT_NE(atlas.chart_of_face[t.face], static_cast<std::int32_t>(ci)) << "read on another chart";
      // On the face, near the grid point.
      const Eigen::Vector3d P = t.point.cast<double>();
      const Eigen::Vector3d v0 = mesh.vertices[mesh.faces[t.face][0]].cast<double>();
      EXPECT_NEAR((P - v0).dot(Normal(mesh, t.face)), 0.0, 1e-6);
      const Eigen::Vector3d X = ch.origin + ch.h * (t.a * ch.t1 + t.b * ch.t2);
      EXPECT_LE((P - X).norm(), (o.rim + 1) * ch.h + 1e-9);
    }
  }
  std::printf("%zu rim texels, %zu read on a neighbour\n", rims, borrowed);
  EXPECT_GT(borrowed, rims * 3 / 4);
}

// ExtendRow: stored Y values that are a linear function of the surface point give rim values on
// the same function where they are read on a neighbour, and the own nearest texel's where the
// neighbour has no row.
TEST(ChartAtlas, ExtendRowReadsTheNeighbourField) {
  const test::SimCapture& c = test::SmallSimCapture();
  const TriMesh& mesh = c.scene->Mesh();
  ChartOptions o;
  o.gutter = 0;
  o.rim = 2;
  o.texel_px = 0.3;
  const ChartAtlas atlas = BuildChartAtlas(mesh, c.frames, o);
  const Eigen::Vector3d grad(300, -200, 100);  // per metre
  std::vector<std::vector<float>> rows(atlas.charts.size());
  for (std::size_t ci = 0; ci < atlas.charts.size(); ++ci) {
    const Chart& ch = atlas.charts[ci];
    rows[ci].assign(ch.dims(), 0.0f);
    for (std::size_t t = 0; t < ch.texels.size(); ++t) rows[ci][t] = static_cast<float>(grad.dot(PointOf(mesh, ch.texels[t])));
    for (int b = 0; b < 2 * ch.blocks; ++b) rows[ci][ch.texels.size() + b] = 7.0f;
  }
  std::vector<double> err;
  std::size_t own = 0;
  for (bool with_sources : {true, false}) {
    for (std::size_t ci = 0; ci < atlas.charts.size(); ci += 3) {
      const Chart& ch = atlas.charts[ci];
      const std::size_t Y = ch.texels.size() + ch.rim.size(), C = ch.blocks + ch.rim_blocks;
      std::vector<float> ext(Y + 2 * C);
      const auto source = [&](std::int32_t f) -> const float* {
        return with_sources ? rows[atlas.chart_of_face[f]].data() : nullptr;
      };
      ExtendRow(atlas, ch, rows[ci].data(), source, ext.data(), ext.data() + Y, ext.data() + Y + C);
      for (std::size_t t = 0; t < ch.texels.size(); ++t) ASSERT_EQ(ext[t], rows[ci][t]);
      for (std::size_t q = 0; q < 2 * C; ++q) ASSERT_NEAR(ext[Y + q], 7.0f, 1e-4);
      for (std::size_t r = 0; r < ch.rim.size(); ++r) {
        const RimTexel& t = ch.rim[r];
        const float v = ext[ch.texels.size() + r];
        if (!with_sources || t.face < 0) {
          ASSERT_EQ(v, rows[ci][t.nearest]);
          ++own;
        } else {
          err.push_back(std::abs(v - grad.dot(t.point.cast<double>())) / (grad.norm() * ch.h));
        }
      }
    }
  }
  ASSERT_GT(err.size(), 1000u);
  ASSERT_GT(own, err.size());
  std::sort(err.begin(), err.end());
  std::printf("rim value against the field, in texel steps of the gradient: median %.4f, p95 %.4f\n",
              err[err.size() / 2], err[err.size() * 95 / 100]);
  EXPECT_LT(err[err.size() / 2], 0.05);
  EXPECT_LT(err[err.size() * 95 / 100], 0.5);
}

// Charts smaller than a grid square (the object shrunk 40 times about its centre, texels as
// before): without a gutter each still holds a texel, the grid point on its seed's vertex, not
// none (a cell of no texels).
TEST(ChartAtlas, AChartSmallerThanATexelKeepsOneTexel) {
  const test::SimCapture& c = test::SmallSimCapture();
  TriMesh small = c.scene->Mesh();
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  for (const Eigen::Vector3f& v : small.vertices) centre += v;
  centre /= static_cast<float>(small.vertices.size());
  for (Eigen::Vector3f& v : small.vertices) v = centre + (v - centre) / 40.0f;
  ChartOptions o;
  o.gutter = 0;
  const ChartAtlas atlas = BuildChartAtlas(small, c.frames, o);
  ASSERT_GT(atlas.charts.size(), 10u);
  std::size_t single = 0;
  for (const Chart& ch : atlas.charts) {
    ASSERT_FALSE(ch.texels.empty());
    single += ch.texels.size() == 1;
    for (const ChartTexel& t : ch.texels)
      EXPECT_LE((ch.Grid(PointOf(small, t)) - Eigen::Vector2d(t.a, t.b)).norm(), 1e-3) << "on a member";
  }
  std::printf("%zu charts, %zu of them of one texel\n", atlas.charts.size(), single);
  EXPECT_GT(single, 0u);
}

TEST(ChartAtlas, TheSameInputsGrowTheSameCharts) {
  const test::SimCapture& c = test::SmallSimCapture();
  const ChartAtlas a = BuildChartAtlas(c.scene->Mesh(), c.frames, GutterOptions());
  const ChartAtlas& b = Atlas();
  EXPECT_EQ(a.chart_of_face, b.chart_of_face);
  ASSERT_EQ(a.charts.size(), b.charts.size());
  for (std::size_t i = 0; i < a.charts.size(); ++i) EXPECT_EQ(a.charts[i].dims(), b.charts[i].dims());
  ChartOptions bad;
  bad.normal_dot = 1.5;
  EXPECT_THROW(BuildChartAtlas(c.scene->Mesh(), c.frames, bad), Error);
}

}  // namespace
}  // namespace er
