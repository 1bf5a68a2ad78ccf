#include "host/eigen/cell_eigen.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>

#include "host/eigen/leading_eigen.h"

namespace er {
namespace {

// Flips each column so its largest-magnitude entry is positive: eigenvectors are defined up to
// sign, and a fixed choice makes results reproducible and G comparable between runs.
void FixSigns(Eigen::MatrixXd& V) {
  for (Eigen::Index j = 0; j < V.cols(); ++j) {
    Eigen::Index i = 0;
    V.col(j).cwiseAbs().maxCoeff(&i);
    if (V(i, j) < 0) V.col(j) = -V.col(j);
  }
}

}  // namespace

const char* MeanModeName(MeanMode m) {
  return m == MeanMode::kScalar ? "scalar" : "per-texel";
}

MeanMode ParseMeanMode(const std::string& name) {
  if (name == "scalar") return MeanMode::kScalar;
  if (name == "per-texel") return MeanMode::kPerTexel;
  throw Error("mean mode '" + name + "': expected scalar or per-texel");
}

Status EigenOptions::Check() const {
  if (!(eigenratio > 0.0 && eigenratio <= 1.0))
    return {Code::kInvalidArgument, "eigenratio " + std::to_string(eigenratio) + ": expected 0 < T <= 1"};
  if (max_k < 0) return {Code::kInvalidArgument, "max_k must be >= 0 (0 = no limit)"};
  if (list_eigenvalues < 0) return {Code::kInvalidArgument, "list_eigenvalues must be >= 0"};
  if (!(zero_eigen_rel >= 0.0 && zero_eigen_rel < 1.0))
    return {Code::kInvalidArgument, "zero_eigen_rel: expected 0 <= value < 1"};
  return Status::Ok();
}

int ChooseK(const std::function<double(int)>& eigenvalue, int count, double total,
            const EigenOptions& options) {
  if (count == 0) return 0;
  const double lmax = eigenvalue(0);
  if (!(lmax > 0.0) || !(total > 0.0)) return 0;
  const double floor = options.zero_eigen_rel * lmax;
  const int cap = options.max_k > 0 ? std::min(count, options.max_k) : count;
  // Summed largest first, in order: the NumPy reference sums the same way (np.cumsum).
  double acc = 0.0;
  for (int k = 1; k <= cap; ++k) {
    const double l = eigenvalue(k - 1);
    if (!(l > floor)) return k - 1;  // numerically zero: a rank-r matrix stops at r
    acc += l;
    if (acc >= options.eigenratio * total) return k;
  }
  return cap;
}

int ChooseK(std::span<const double> ev, const EigenOptions& options) {
  double total = 0.0;
  for (double l : ev) total += l;
  return ChooseK([&](int i) { return ev[static_cast<std::size_t>(i)]; }, static_cast<int>(ev.size()), total,
                 options);
}

CellEigenResult CompressCell(const Eigen::Ref<const Eigen::MatrixXf>& X, const EigenOptions& options) {
  ThrowIfError(options.Check());
  const Eigen::Index M = X.rows(), D = X.cols();
  if (M < 1 || D < 1)
    throw Error("cell matrix is " + std::to_string(M) + " x " + std::to_string(D) + ": needs >= 1 x 1");

  CellEigenResult out;
  CellBasis& b = out.basis;
  // The stored (float) mean is what is subtracted, so synthesis adds back exactly what left.
  Eigen::MatrixXd Xa = X.cast<double>();
  if (options.mean == MeanMode::kScalar) {
    const float e = static_cast<float>(Xa.mean());
    b.mean.assign(1, e);
    Xa.array() -= static_cast<double>(e);
  } else {
    const Eigen::RowVectorXf mu = Xa.colwise().mean().cast<float>();
    b.mean.assign(mu.data(), mu.data() + D);
    Xa.rowwise() -= mu.cast<double>();
  }

  const bool poses_route = options.route == GramRoute::kPoses ||
                           (options.route == GramRoute::kAuto && M <= D);
  const Eigen::Index n = poses_route ? M : D;
  // Double for the Gram matrix: its small eigenvalues decide k and the rank floor.
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(n, n);
  if (poses_route)
    gram.selfadjointView<Eigen::Lower>().rankUpdate(Xa);
  else
    gram.selfadjointView<Eigen::Lower>().rankUpdate(Xa.transpose());
  // Only min(M, D) eigenvalues can be non-zero; the rest of the larger route are rounding.
  const int r = static_cast<int>(std::min(M, D));

  int k = 0;
  Eigen::MatrixXd U;  // the k leading eigenvectors of the Gram matrix
  if (options.solver == EigenSolver::kFull) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(gram);  // reads the lower triangle only
    if (es.info() != Eigen::Success) throw Error("eigen-decomposition did not converge", Code::kFault);
    out.eigenvalues.resize(static_cast<std::size_t>(r));
    for (int i = 0; i < r; ++i) out.eigenvalues[static_cast<std::size_t>(i)] = std::max(0.0, es.eigenvalues()(n - 1 - i));
    for (double l : out.eigenvalues) out.total += l;
    k = ChooseK(out.eigenvalues, options);
    U = es.eigenvectors().rightCols(k).rowwise().reverse();
  } else {
    gram.triangularView<Eigen::StrictlyUpper>() = gram.transpose();
    LeadingEigen le(gram);
    auto value = [&](int i) { return std::max(0.0, le.Value(i)); };
    out.total = std::max(0.0, le.Trace());
    k = ChooseK(value, r, out.total, options);
    const int listed = options.all_eigenvalues ? r : std::min(r, std::max(k + 1, options.list_eigenvalues));
    for (int i = 0; i < listed; ++i) out.eigenvalues.push_back(value(i));
    U = le.Vectors(k);
  }
  double acc = 0.0;
  for (int i = 0; i < k; ++i) acc += out.eigenvalues[static_cast<std::size_t>(i)];
  out.ratio = out.total > 0.0 ? acc / out.total : 1.0;

  Eigen::MatrixXd V(D, k);
  if (poses_route) {
    // V = Xa^T U / sqrt(lambda); normalising by the column norm (= sqrt(lambda) in exact
    // arithmetic) keeps V orthonormal to rounding even for small lambda.
    V.noalias() = Xa.transpose() * U;
    for (int j = 0; j < k; ++j) V.col(j) /= V.col(j).norm();
  } else {
    V = U;
  }
  FixSigns(V);
  b.V = V.cast<float>();
  // G from the float V that is stored: the projection synthesis will actually use.
  b.G = (Xa * b.V.cast<double>()).cast<float>();
  return out;
}

Eigen::MatrixXf Synthesize(const CellBasis& b) {
  Eigen::MatrixXf R(b.rows(), b.dims());
  if (b.k() > 0)
    R.noalias() = b.G * b.V.transpose();
  else
    R.setZero();
  if (b.mean.size() == 1) {
    R.array() += b.mean[0];
  } else {
    R.rowwise() += Eigen::Map<const Eigen::RowVectorXf>(b.mean.data(), b.dims());
  }
  return R;
}

void SynthesizeRow(const CellBasis& b, std::span<const float> g, std::span<float> out) {
  if (static_cast<int>(g.size()) != b.k() || static_cast<int>(out.size()) != b.dims())
    throw Error("SynthesizeRow: " + std::to_string(g.size()) + " coefficients for k = " +
                std::to_string(b.k()) + ", " + std::to_string(out.size()) + " outputs for D = " +
                std::to_string(b.dims()));
  Eigen::Map<Eigen::VectorXf> o(out.data(), b.dims());
  Eigen::Map<const Eigen::VectorXf> gv(g.data(), b.k());
  if (b.k() > 0)
    o.noalias() = b.V * gv;
  else
    o.setZero();
  if (b.mean.size() == 1)
    o.array() += b.mean[0];
  else
    o += Eigen::Map<const Eigen::VectorXf>(b.mean.data(), b.dims());
}

}  // namespace er
