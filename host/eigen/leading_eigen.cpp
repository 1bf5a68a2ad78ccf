#include "host/eigen/leading_eigen.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace er {
namespace {
constexpr double kEps = std::numeric_limits<double>::epsilon();
}  // namespace

LeadingEigen::LeadingEigen(const Eigen::MatrixXd& A) : tri_(A) {
  d_ = tri_.diagonal();
  e_ = tri_.subDiagonal();
  const int n = size();
  for (int i = 0; i < n; ++i) trace_ += d_(i);
  // Gershgorin bounds of T hold every eigenvalue.
  lo_ = std::numeric_limits<double>::max();
  hi_ = std::numeric_limits<double>::lowest();
  for (int i = 0; i < n; ++i) {
    const double r = (i > 0 ? std::abs(e_(i - 1)) : 0.0) + (i + 1 < n ? std::abs(e_(i)) : 0.0);
    lo_ = std::min(lo_, d_(i) - r);
    hi_ = std::max(hi_, d_(i) + r);
  }
  norm_ = std::max({std::abs(lo_), std::abs(hi_), std::numeric_limits<double>::min()});
  const double pad = 2 * kEps * norm_ * n;
  lo_ -= pad;
  hi_ += pad;
}

int LeadingEigen::CountBelow(double x) const {
  // Sturm sequence of T - x I: the number of negative pivots of its LDL^T.
  const double tiny = kEps * kEps * norm_;
  int count = 0;
  double q = d_(0) - x;
  for (int i = 0;; ++i) {
    if (std::abs(q) < tiny) q = -tiny;
    if (q < 0) ++count;
    if (i + 1 == size()) break;
    q = d_(i + 1) - x - e_(i) * e_(i) / q;
  }
  return count;
}

void LeadingEigen::CountBelow8(const double* x, int* count) const {
  // Eight independent Sturm sequences in one loop: each alone is bound by the latency of its
  // division, together they run in about the time of one (measured 2.3x faster bisection).
  const double tiny = kEps * kEps * norm_;
  double q[8];
  int c[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int j = 0; j < 8; ++j) q[j] = d_(0) - x[j];
  const int n = size();
  for (int i = 0;; ++i) {
    for (int j = 0; j < 8; ++j) {
      q[j] = std::abs(q[j]) < tiny ? -tiny : q[j];
      c[j] += q[j] < 0;
    }
    if (i + 1 == n) break;
    const double di = d_(i + 1), e2 = e_(i) * e_(i);
    for (int j = 0; j < 8; ++j) q[j] = di - x[j] - e2 / q[j];
  }
  for (int j = 0; j < 8; ++j) count[j] = c[j];
}

double LeadingEigen::Value(int i) {
  const int n = size();
  while (static_cast<int>(values_.size()) <= i) {
    const int j = static_cast<int>(values_.size());  // wanted: ascending index n - 1 - j
    const int idx = n - 1 - j;
    double lo = lo_, hi = values_.empty() ? hi_ : values_.back() + 2 * kEps * norm_;
    if (CountBelow(hi) <= idx) hi = hi_;
    // Invariant: CountBelow(lo) <= idx < CountBelow(hi). Nine-way multisection: eight counts
    // per step shrink the interval 9x.
    while (hi - lo > 2 * kEps * (std::abs(lo) + std::abs(hi)) + kEps * kEps * norm_) {
      double x[8];
      int c[8];
      for (int p = 0; p < 8; ++p) x[p] = lo + (hi - lo) * (p + 1) / 9.0;
      CountBelow8(x, c);
      int p = 0;
      while (p < 8 && c[p] <= idx) ++p;
      const double new_lo = p > 0 ? x[p - 1] : lo, new_hi = p < 8 ? x[p] : hi;
      if (new_lo == lo && new_hi == hi) break;  // no representable progress left
      lo = new_lo;
      hi = new_hi;
    }
    values_.push_back(0.5 * (lo + hi));
  }
  return values_[static_cast<std::size_t>(i)];
}

void LeadingEigen::SolveShifted(double lambda, Eigen::VectorXd& b) const {
  const int n = size();
  const double tiny = kEps * norm_;  // a zero pivot is an exact eigenvalue: perturb, as dstein
  Eigen::VectorXd d = d_.array() - lambda, du(std::max(0, n - 1)), dl(std::max(0, n - 1)),
                  du2 = Eigen::VectorXd::Zero(std::max(0, n - 2));
  if (n > 1) du = e_, dl = e_;
  for (int i = 0; i + 1 < n; ++i) {
    if (std::abs(d(i)) >= std::abs(dl(i))) {
      if (d(i) == 0) d(i) = tiny;
      const double f = dl(i) / d(i);
      d(i + 1) -= f * du(i);
      b(i + 1) -= f * b(i);
    } else {  // swap rows i and i + 1
      const double f = d(i) / dl(i);
      d(i) = dl(i);
      const double t = d(i + 1);
      d(i + 1) = du(i) - f * t;
      if (i + 2 < n) {
        du2(i) = du(i + 1);
        du(i + 1) = -f * du2(i);
      }
      du(i) = t;
      const double tb = b(i);
      b(i) = b(i + 1);
      b(i + 1) = tb - f * b(i + 1);
    }
  }
  if (d(n - 1) == 0) d(n - 1) = tiny;
  b(n - 1) /= d(n - 1);
  if (n > 1) b(n - 2) = (b(n - 2) - du(n - 2) * b(n - 1)) / d(n - 2);
  for (int i = n - 3; i >= 0; --i) b(i) = (b(i) - du(i) * b(i + 1) - du2(i) * b(i + 2)) / d(i);
}

Eigen::MatrixXd LeadingEigen::Vectors(int k) {
  const int n = size();
  Eigen::MatrixXd Z(n, k);
  for (int j = 0; j < k; ++j) {
    const double lambda = Value(j);
    // A fixed, non-special start vector keeps results reproducible.
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x(i) = 1.0 + 0.5 * std::sin(1.0 + 0.7 * i + 0.3 * j);
    for (int it = 0; it < 3; ++it) {
      SolveShifted(lambda, x);
      // Orthogonalise against earlier vectors of the same cluster (dstein's criterion).
      for (int p = 0; p < j; ++p)
        if (std::abs(Value(p) - lambda) < 1e-3 * norm_) x -= Z.col(p).dot(x) * Z.col(p);
      x /= x.norm();
    }
    Z.col(j) = x;
  }
  // Back to A's basis: A = Q T Q^T.
  return tri_.matrixQ() * Z;
}

}  // namespace er
