// Chart cells (host/cells/chart_atlas.h) on the small simulated capture's true mesh and poses:
// the atlas's geometry, its interpolation weights, and synthesis from a chart-cell model.
#include <gtest/gtest.h>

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

const ChartAtlas& Atlas(ChartOptions o = {}) {
  static const ChartAtlas atlas = [&] {
    const test::SimCapture& c = test::SmallSimCapture();
    return BuildChartAtlas(c.scene->Mesh(), c.frames, o);
  }();
  return atlas;
}

TEST(ChartAtlas, EveryTexelLiesOnAFaceOfItsChartAndAtItsGridPoint) {
  const test::SimCapture& c = test::SmallSimCapture();
  const TriMesh& mesh = c.scene->Mesh();
  const ChartOptions o;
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
    std::vector<double> y(ch.texels.size()), cr(ch.blocks);
    for (std::size_t t = 0; t < ch.texels.size(); ++t) y[t] = 3.0 * ch.texels[t].a - 2.0 * ch.texels[t].b + 7.0;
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
    for (int i = 0; i < wc.count; ++i) csum += wc.weight[i];
    EXPECT_NEAR(csum, 1.0, 1e-5);
  }
  ASSERT_GT(points, 500u);
  EXPECT_GT(cubic, points / 3);
}

TEST(ChartAtlas, TheSameInputsGrowTheSameCharts) {
  const test::SimCapture& c = test::SmallSimCapture();
  const ChartAtlas a = BuildChartAtlas(c.scene->Mesh(), c.frames, ChartOptions{});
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
