// Figure 4's spectrum (host/synth/spectrum.h) against cells of known rank, with the residual
// checked against an independent SVD reconstruction.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/SVD>

#include "host/eigen/compress_cells.h"
#include "host/eigen/synthetic_cells.h"
#include "host/synth/spectrum.h"

namespace er {
namespace {

std::vector<CellInput> LowRankCells(int rank) {
  std::vector<CellInput> cells;
  for (int i = 0; i < 3; ++i) {
    CellInput c;
    c.cell_id = static_cast<std::uint32_t>(i);
    c.X = MakeLowRankCell(30 + 5 * i, 45, rank, 11 + i);
    for (int m = 0; m < c.X.rows(); ++m) c.poses.push_back(static_cast<std::uint32_t>(m));
    cells.push_back(std::move(c));
  }
  return cells;
}

CompressOptions AllEigenvalues() {
  CompressOptions o;
  o.keep_eigenvalues = true;
  o.eigen.all_eigenvalues = true;
  o.threads = 1;
  return o;
}

TEST(Spectrum, ReachesOneAndZeroErrorAtTheRank) {
  const int rank = 4;
  const std::vector<CellInput> cells = LowRankCells(rank);
  const nlohmann::json s = SpectrumSummary(CompressCells(cells, AllEigenvalues()), 10);
  ASSERT_EQ(s["cells"].get<int>(), 3);
  EXPECT_EQ(s["cells_skipped"].get<int>(), 0);
  const auto ratio = s["eigen_ratio"].get<std::vector<double>>();
  const auto err = s["rms_error"].get<std::vector<double>>();
  ASSERT_EQ(ratio.size(), 10u);
  for (int d = 1; d < rank; ++d) {
    EXPECT_LT(ratio[d - 1], 1.0 - 1e-4) << d;
    EXPECT_GT(err[d - 1], 0.1) << d;
    EXPECT_LE(ratio[d - 1], ratio[d]) << d;
    EXPECT_GE(err[d - 1], err[d]) << d;
  }
  EXPECT_NEAR(ratio[rank - 1], 1.0, 1e-6);
  EXPECT_LT(err[rank - 1], 1e-3 * s["rms_error_at_0"].get<double>());
  EXPECT_NEAR(ratio[9], 1.0, 1e-6);
}

// The RMS error at d equals that of the best rank-d reconstruction of the mean-removed cells,
// computed here by SVD (not from eigenvalues), and at d = 0 the RMS around the per-texel mean.
TEST(Spectrum, ErrorMatchesTheRankDReconstruction) {
  SyntheticCellSpec spec;
  spec.poses = 40;
  spec.values = 60;
  std::vector<CellInput> cells(2);
  for (int i = 0; i < 2; ++i) {
    spec.seed = 5 + i;
    cells[i].X = MakeSyntheticCell(spec);
    for (int m = 0; m < spec.poses; ++m) cells[i].poses.push_back(static_cast<std::uint32_t>(m));
  }
  const nlohmann::json s = SpectrumSummary(CompressCells(cells, AllEigenvalues()), 6);
  double values = 0, res0 = 0;
  std::vector<double> res(6, 0.0);
  for (const CellInput& c : cells) {
    Eigen::MatrixXd Xa = c.X.cast<double>();
    Xa.rowwise() -= Xa.colwise().mean();
    values += static_cast<double>(Xa.size());
    res0 += Xa.squaredNorm();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Xa, Eigen::ComputeThinU | Eigen::ComputeThinV);
    for (int d = 1; d <= 6; ++d) {
      const Eigen::MatrixXd R = svd.matrixU().leftCols(d) * svd.singularValues().head(d).asDiagonal() *
                                svd.matrixV().leftCols(d).transpose();
      res[d - 1] += (Xa - R).squaredNorm();
    }
  }
  EXPECT_NEAR(s["rms_error_at_0"].get<double>(), std::sqrt(res0 / values), 1e-3);
  const auto err = s["rms_error"].get<std::vector<double>>();
  for (int d = 1; d <= 6; ++d) EXPECT_NEAR(err[d - 1], std::sqrt(res[d - 1] / values), 2e-3) << d;
}

TEST(Spectrum, CellsWithoutTheirWholeSpectrumAreSkipped) {
  const std::vector<CellInput> cells = LowRankCells(5);
  CompressOptions o = AllEigenvalues();
  o.eigen.all_eigenvalues = false;  // only the first k + 1 eigenvalues are listed
  const nlohmann::json s = SpectrumSummary(CompressCells(cells, o), 8);
  EXPECT_EQ(s["cells"].get<int>(), 0);
  EXPECT_EQ(s["cells_skipped"].get<int>(), 3);
  // Accumulated over batches = one summary of all.
  SpectrumAccumulator acc(8);
  const std::vector<CellInput> a(cells.begin(), cells.begin() + 1), b(cells.begin() + 1, cells.end());
  acc.Add(CompressCells(a, AllEigenvalues()));
  acc.Add(CompressCells(b, AllEigenvalues()));
  const nlohmann::json whole = SpectrumSummary(CompressCells(cells, AllEigenvalues()), 8);
  const nlohmann::json parts = acc.Summary();
  for (int d = 0; d < 8; ++d) {
    EXPECT_NEAR(parts["eigen_ratio"][d].get<double>(), whole["eigen_ratio"][d].get<double>(), 1e-12);
    EXPECT_NEAR(parts["rms_error"][d].get<double>(), whole["rms_error"][d].get<double>(), 1e-9);
  }
  EXPECT_THROW(SpectrumAccumulator(0), Error);
}

// What etex compress stores: only the first max_dims eigenvalues and the trace per cell give the
// same summary as every cell's whole spectrum.
TEST(Spectrum, FirstDimsAndTheTotalEqualTheWholeSpectrum) {
  SyntheticCellSpec spec;
  spec.poses = 50;
  spec.values = 70;
  spec.noise_sigma = 0.5;
  std::vector<CellInput> cells(3);
  for (int i = 0; i < 3; ++i) {
    spec.seed = 21 + i;
    cells[i].X = MakeSyntheticCell(spec);
    for (int m = 0; m < spec.poses; ++m) cells[i].poses.push_back(static_cast<std::uint32_t>(m));
  }
  CompressOptions o;
  o.keep_eigenvalues = true;
  o.eigen.list_eigenvalues = 8;
  o.threads = 1;
  const CompressResult truncated = CompressCells(cells, o);
  for (const CellResult& c : truncated.cells) {
    ASSERT_LT(c.eigenvalues.size(), 50u);  // really truncated, so the total must come from the trace
    ASSERT_GE(c.eigenvalues.size(), 8u);
  }
  const nlohmann::json part = SpectrumSummary(truncated, 8);
  const nlohmann::json whole = SpectrumSummary(CompressCells(cells, AllEigenvalues()), 8);
  EXPECT_EQ(part["cells"].get<int>(), 3);
  EXPECT_EQ(part["cells_skipped"].get<int>(), 0);
  for (int d = 0; d < 8; ++d) {
    EXPECT_NEAR(part["eigen_ratio"][d].get<double>(), whole["eigen_ratio"][d].get<double>(), 1e-9) << d;
    EXPECT_NEAR(part["rms_error"][d].get<double>(), whole["rms_error"][d].get<double>(), 1e-6) << d;
  }
  EXPECT_NEAR(part["rms_error_at_0"].get<double>(), whole["rms_error_at_0"].get<double>(), 1e-6);
  EXPECT_NEAR(part["rms_error_at_k"].get<double>(), whole["rms_error_at_k"].get<double>(), 1e-6);
  // Fewer listed than plotted: skipped, not extrapolated.
  o.eigen.list_eigenvalues = 0;
  EXPECT_EQ(SpectrumSummary(CompressCells(cells, o), 40)["cells_skipped"].get<int>(), 3);
}

}  // namespace
}  // namespace er
