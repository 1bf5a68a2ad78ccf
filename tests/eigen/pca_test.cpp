#include "host/eigen/cell_eigen.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include "host/eigen/synthetic_cells.h"

namespace er {
namespace {

EigenOptions Opts(double T, MeanMode mean = MeanMode::kPerTexel, GramRoute route = GramRoute::kAuto) {
  EigenOptions o;
  o.eigenratio = T;
  o.mean = mean;
  o.route = route;
  return o;
}

double MaxAbs(const Eigen::MatrixXf& A, const Eigen::MatrixXf& B) {
  return (A - B).cwiseAbs().maxCoeff();
}

// 1e-3 of the 0..255 range: float storage of V and G leaves ~1e-5; anything near this is a bug.
constexpr double kExact = 0.255;

TEST(CellEigen, ExactAtRankWithPerTexelMean) {
  for (int r : {1, 3, 7}) {
    const Eigen::MatrixXf X = MakeLowRankCell(120, 600, r, 10 + r);
    const CellEigenResult e = CompressCell(X, Opts(1.0));
    EXPECT_EQ(e.basis.k(), r) << "rank " << r;
    EXPECT_LT(MaxAbs(Synthesize(e.basis), X), kExact) << "rank " << r;
    // Eigenvalues beyond the rank are numerically zero.
    EXPECT_LT(e.eigenvalues[r], 1e-9 * e.eigenvalues[0]);
  }
}

TEST(CellEigen, EigenvaluesMatchSvdAndVIsOrthonormal) {
  const Eigen::MatrixXf X = MakeSyntheticCell({.poses = 40, .values = 90, .rank = 4, .seed = 3});
  EigenOptions o = Opts(0.9999);
  o.all_eigenvalues = true;
  const CellEigenResult e = CompressCell(X, o);
  // Independent ground truth: squared singular values of the mean-removed matrix.
  Eigen::MatrixXd Xa = X.cast<double>();
  Xa.rowwise() -= Eigen::Map<const Eigen::RowVectorXf>(e.basis.mean.data(), 90).cast<double>();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Xa);
  for (int i = 0; i < 40; ++i)
    EXPECT_NEAR(e.eigenvalues[i], svd.singularValues()(i) * svd.singularValues()(i),
                1e-9 * e.eigenvalues[0]) << i;
  const int k = e.basis.k();
  ASSERT_GT(k, 0);
  const Eigen::MatrixXf VtV = e.basis.V.transpose() * e.basis.V;
  EXPECT_LT((VtV - Eigen::MatrixXf::Identity(k, k)).cwiseAbs().maxCoeff(), 1e-5);
  // The ratio reported is the one Eq. 13 defines, and it meets T.
  double acc = 0;
  for (int i = 0; i < k; ++i) acc += e.eigenvalues[i];
  EXPECT_NEAR(e.ratio, acc / e.total, 1e-12);
  EXPECT_GE(e.ratio, 0.9999);
}

TEST(CellEigen, KGrowsWithThreshold) {
  const Eigen::MatrixXf X = MakeSyntheticCell({.poses = 120, .values = 300, .rank = 3, .highlights = 2, .seed = 5});
  int previous = 0;
  for (double T : {0.5, 0.8, 0.9, 0.95, 0.99, 0.995, 0.999, 0.9999, 0.99999, 1.0}) {
    const int k = CompressCell(X, Opts(T)).basis.k();
    EXPECT_GE(k, previous) << "T = " << T;
    EXPECT_LE(k, 120);
    previous = k;
  }
  // Noise makes the matrix full rank, so T = 1 keeps nearly everything and T = 0.5 very little.
  EXPECT_GT(previous, 50);
  EXPECT_LE(CompressCell(X, Opts(0.5)).basis.k(), 3);
}

TEST(CellEigen, BothGramRoutesAgree) {
  // M < D and M > D: the M x M and D x D routes must give the same spectrum and synthesis.
  for (auto [M, D] : {std::pair{30, 80}, std::pair{90, 25}}) {
    const Eigen::MatrixXf X = MakeSyntheticCell({.poses = M, .values = D, .rank = 3, .seed = 7});
    EigenOptions oa = Opts(0.999, MeanMode::kPerTexel, GramRoute::kPoses), ob = oa;
    ob.route = GramRoute::kValues;
    oa.all_eigenvalues = ob.all_eigenvalues = true;
    const CellEigenResult a = CompressCell(X, oa);
    const CellEigenResult b = CompressCell(X, ob);
    ASSERT_EQ(a.eigenvalues.size(), static_cast<std::size_t>(std::min(M, D)));
    ASSERT_EQ(a.eigenvalues.size(), b.eigenvalues.size());
    for (std::size_t i = 0; i < a.eigenvalues.size(); ++i)
      EXPECT_NEAR(a.eigenvalues[i], b.eigenvalues[i], 1e-9 * a.eigenvalues[0]) << M << "x" << D << " #" << i;
    EXPECT_EQ(a.basis.k(), b.basis.k());
    EXPECT_LT(MaxAbs(Synthesize(a.basis), Synthesize(b.basis)), 1e-3);
    // With the sign convention, V itself agrees column by column.
    EXPECT_LT(MaxAbs(a.basis.V, b.basis.V), 1e-4);
  }
}

// The leading-eigenpair solver against Eigen's full SelfAdjointEigenSolver: same k, spectrum,
// V and G, over thresholds that give small and large k, both routes and a rank-deficient cell.
TEST(CellEigen, LeadingSolverMatchesFullSolver) {
  struct Case { Eigen::MatrixXf X; double T; };
  const Case cases[] = {
      {MakeSyntheticCell({.poses = 120, .values = 600, .rank = 4, .highlights = 2, .seed = 31}), 0.999},
      {MakeSyntheticCell({.poses = 120, .values = 600, .rank = 4, .highlights = 2, .seed = 31}), 0.99999},
      {MakeSyntheticCell({.poses = 80, .values = 30, .rank = 3, .highlights = 1, .seed = 32}), 0.9999},
      {MakeLowRankCell(60, 200, 6, 33), 1.0},
  };
  for (const Case& c : cases) {
    EigenOptions full = Opts(c.T);
    full.solver = EigenSolver::kFull;
    EigenOptions lead = Opts(c.T);
    lead.all_eigenvalues = true;
    const CellEigenResult f = CompressCell(c.X, full), l = CompressCell(c.X, lead);
    ASSERT_EQ(f.basis.k(), l.basis.k()) << c.X.rows() << "x" << c.X.cols() << " T " << c.T;
    ASSERT_EQ(f.eigenvalues.size(), l.eigenvalues.size());
    for (std::size_t i = 0; i < f.eigenvalues.size(); ++i)
      EXPECT_NEAR(f.eigenvalues[i], l.eigenvalues[i], 1e-11 * f.eigenvalues[0]) << i;
    EXPECT_NEAR(f.total, l.total, 1e-12 * f.total);
    EXPECT_LT(MaxAbs(f.basis.V, l.basis.V), 1e-4);
    EXPECT_LT(MaxAbs(f.basis.G, l.basis.G), 1e-2);
    const int k = l.basis.k();
    const Eigen::MatrixXf VtV = l.basis.V.transpose() * l.basis.V;
    EXPECT_LT((VtV - Eigen::MatrixXf::Identity(k, k)).cwiseAbs().maxCoeff(), 1e-5);
  }
}

TEST(CellEigen, ScalarAndPerTexelMeanBothExactAtFullRank) {
  const int r = 4;
  const Eigen::MatrixXf X = MakeLowRankCell(60, 150, r, 21);
  const CellEigenResult t = CompressCell(X, Opts(1.0, MeanMode::kPerTexel));
  const CellEigenResult s = CompressCell(X, Opts(1.0, MeanMode::kScalar));
  ASSERT_EQ(s.basis.mean.size(), 1u);
  ASSERT_EQ(t.basis.mean.size(), 150u);
  // The scalar mean leaves the column means in Xa: one more dimension, still exact.
  EXPECT_EQ(t.basis.k(), r);
  EXPECT_EQ(s.basis.k(), r + 1);
  EXPECT_LT(MaxAbs(Synthesize(t.basis), X), kExact);
  EXPECT_LT(MaxAbs(Synthesize(s.basis), X), kExact);
  EXPECT_NEAR(s.basis.mean[0], X.cast<double>().mean(), 1e-3);
}

TEST(CellEigen, RankFloorAndMaxK) {
  const Eigen::MatrixXf X = MakeLowRankCell(50, 70, 5, 2);
  EigenOptions o = Opts(1.0);
  EXPECT_EQ(CompressCell(X, o).basis.k(), 5);  // never past the rank, even at T = 1
  o.max_k = 2;
  const CellEigenResult e = CompressCell(X, o);
  EXPECT_EQ(e.basis.k(), 2);
  EXPECT_EQ(e.basis.G.cols(), 2);
  EXPECT_LT(e.ratio, 1.0);
}

TEST(CellEigen, ConstantCellKeepsOnlyTheMean) {
  const Eigen::MatrixXf X = Eigen::MatrixXf::Constant(10, 20, 77.0f);
  const CellEigenResult e = CompressCell(X, Opts(0.999));
  EXPECT_EQ(e.basis.k(), 0);
  EXPECT_LT(MaxAbs(Synthesize(e.basis), X), 1e-4);
}

TEST(CellEigen, SynthesizeRowMatchesMatrix) {
  const Eigen::MatrixXf X = MakeSyntheticCell({.poses = 20, .values = 45, .seed = 9});
  const CellEigenResult e = CompressCell(X, Opts(0.99));
  const Eigen::MatrixXf R = Synthesize(e.basis);
  std::vector<float> g(e.basis.k()), row(45);
  for (int j = 0; j < e.basis.k(); ++j) g[j] = e.basis.G(7, j);
  SynthesizeRow(e.basis, g, row);
  for (int d = 0; d < 45; ++d) EXPECT_NEAR(row[d], R(7, d), 1e-3);
  EXPECT_THROW(SynthesizeRow(e.basis, std::span<const float>(g).first(0), row), Error);
}

TEST(CellEigen, RejectsBadOptionsAndSizes) {
  const Eigen::MatrixXf X = MakeLowRankCell(5, 6, 2, 1);
  EXPECT_THROW(CompressCell(X, Opts(0.0)), Error);
  EXPECT_THROW(CompressCell(X, Opts(1.5)), Error);
  EXPECT_THROW(CompressCell(Eigen::MatrixXf(0, 4), Opts(0.9)), Error);
  EXPECT_THROW(ParseMeanMode("median"), Error);
}

TEST(CellEigen, ChooseKFollowsEq13) {
  const std::vector<double> ev = {50, 30, 15, 5, 0};  // total 100
  EigenOptions o;
  o.eigenratio = 0.8;
  EXPECT_EQ(ChooseK(ev, o), 2);
  o.eigenratio = 0.81;
  EXPECT_EQ(ChooseK(ev, o), 3);
  o.eigenratio = 1.0;
  EXPECT_EQ(ChooseK(ev, o), 4);  // the zero eigenvalue is never kept
  o.zero_eigen_rel = 0.2;        // 5 < 0.2 * 50: numerically zero now
  EXPECT_EQ(ChooseK(ev, o), 3);
}

}  // namespace
}  // namespace er
