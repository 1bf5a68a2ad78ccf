#pragma once
// The k largest eigenpairs of a symmetric matrix, without the full spectrum's eigenvectors:
// Householder tridiagonalisation (Eigen), bisection on Sturm counts for the wanted eigenvalues,
// inverse iteration on the tridiagonal for their vectors, and the Householder back-transform.
// Written here because Eigen's SelfAdjointEigenSolver always accumulates all n eigenvectors
// (1.4 ms of a 120 x 120 cell Gram matrix against 0.3 ms for this), and LAPACK's dsyevr is
// not a dependency of the host. Accuracy is LAPACK dstebz/dstein's: eigenvalues to a few ulps of
// ||A||, vectors orthogonalised within clusters.
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace er {

class LeadingEigen {
 public:
  // A: symmetric n x n (both triangles filled).
  explicit LeadingEigen(const Eigen::MatrixXd& A);

  int size() const { return static_cast<int>(d_.size()); }
  // The sum of all eigenvalues (exact in exact arithmetic: the trace).
  double Trace() const { return trace_; }
  // The i-th largest eigenvalue (i = 0 is the largest); computed on first request.
  double Value(int i);
  // Unit eigenvectors of the k largest eigenvalues as columns (n x k), sign as they come.
  Eigen::MatrixXd Vectors(int k);

 private:
  // Number of eigenvalues of the tridiagonal below x.
  int CountBelow(double x) const;
  // The same at eight points at once.
  void CountBelow8(const double* x, int* count) const;
  // Solves (T - lambda I) x = b in place (partial pivoting, as LAPACK dgtsv).
  void SolveShifted(double lambda, Eigen::VectorXd& b) const;

  Eigen::Tridiagonalization<Eigen::MatrixXd> tri_;
  Eigen::VectorXd d_, e_;  // diagonal and sub-diagonal of T
  double trace_ = 0, lo_ = 0, hi_ = 0, norm_ = 0;
  std::vector<double> values_;  // descending, filled lazily
};

}  // namespace er
