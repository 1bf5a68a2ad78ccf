#include "host/eigen/compress_cells.h"

#include <gtest/gtest.h>

#include "host/eigen/synthetic_cells.h"

namespace er {
namespace {

std::vector<CellInput> SampleCells(int n) {
  std::vector<CellInput> cells;
  for (int i = 0; i < n; ++i) {
    CellInput c;
    c.cell_id = static_cast<std::uint32_t>(1000 + i);
    const int M = 30 + 5 * (i % 4), N = 20 + i % 7;
    c.texels = N;
    const int D = N + 2 * ((N + 3) / 4);  // Y per texel, Cr and Cb per four texels
    c.X = MakeSyntheticCell({.poses = M, .values = D, .rank = 2 + i % 3, .highlights = i % 2, .seed = 50u + i});
    for (int m = 0; m < M; ++m) c.poses.push_back(static_cast<std::uint32_t>(m));
    cells.push_back(std::move(c));
  }
  return cells;
}

TEST(CompressCells, SameResultsForAnyThreadCount) {
  const std::vector<CellInput> cells = SampleCells(13);
  CompressOptions o;
  o.threads = 1;
  const CompressResult a = CompressCells(cells, o);
  for (int t : {2, 3, 8}) {
    o.threads = t;
    const CompressResult b = CompressCells(cells, o);
    ASSERT_EQ(a.cells.size(), b.cells.size());
    for (std::size_t i = 0; i < a.cells.size(); ++i) {
      EXPECT_TRUE(a.cells[i].basis.V == b.cells[i].basis.V) << t << " threads, cell " << i;
      EXPECT_TRUE(a.cells[i].basis.G == b.cells[i].basis.G) << t << " threads, cell " << i;
      EXPECT_EQ(a.cells[i].basis.mean, b.cells[i].basis.mean);
    }
    EXPECT_EQ(a.summary.avg_k, b.summary.avg_k);
    EXPECT_EQ(a.summary.error_per_value, b.summary.error_per_value);
  }
}

TEST(CompressCells, SummaryFollowsEq14AndMeasuredError) {
  const std::vector<CellInput> cells = SampleCells(9);
  CompressOptions o;
  o.threads = 2;
  const CompressResult r = CompressCells(cells, o);
  double ks = 0, raw = 0, stored = 0, rawd = 0, storedd = 0, abs_sum = 0, values = 0, worst = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const double M = cells[i].X.rows(), D = cells[i].X.cols(), N = cells[i].texels;
    const double k = r.cells[i].basis.k();
    ks += k;
    raw += 3 * M * N;
    stored += k * (M + 3 * N);
    rawd += M * D;
    storedd += k * (M + D);
    // The error recomputed here from the stored basis, independently of the summary code.
    const Eigen::MatrixXf R = Synthesize(r.cells[i].basis);
    abs_sum += (R - cells[i].X).cwiseAbs().cast<double>().sum();
    worst = std::max<double>(worst, (R - cells[i].X).cwiseAbs().maxCoeff());
    values += M * D;
  }
  EXPECT_DOUBLE_EQ(r.summary.avg_k, ks / cells.size());
  EXPECT_NEAR(r.summary.compression_ratio, raw / stored, 1e-12 * raw / stored);
  EXPECT_NEAR(r.summary.compression_ratio_d, rawd / storedd, 1e-12 * rawd / storedd);
  EXPECT_NEAR(r.summary.error_per_value, abs_sum / values, 1e-6);
  EXPECT_FLOAT_EQ(r.summary.max_abs_error, worst);
  EXPECT_EQ(r.summary.cells, cells.size());
  // Noise sigma is 1: at T = 0.999 the residual is of that order, not zero and not large.
  EXPECT_GT(r.summary.error_per_value, 0.05);
  EXPECT_LT(r.summary.error_per_value, 2.0);
  EXPECT_GT(r.summary.compression_ratio, 1.0);
}

TEST(CompressCells, RejectsMismatchedPosesAndPropagatesErrors) {
  std::vector<CellInput> cells = SampleCells(3);
  cells[1].poses.pop_back();
  EXPECT_THROW(CompressCells(cells, {}), Error);
  cells = SampleCells(3);
  cells[2].X.resize(0, 5);
  cells[2].poses.clear();
  CompressOptions o;
  o.threads = 2;
  EXPECT_THROW(CompressCells(cells, o), Error);  // from the worker, rethrown on the caller
  o.threads = -1;
  EXPECT_THROW(CompressCells(SampleCells(1), o), Error);
}

}  // namespace
}  // namespace er
