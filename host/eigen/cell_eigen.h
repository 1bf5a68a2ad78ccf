#pragma once
// One cell's eigenspace (the paper's section 2.2): the cell's M x D sample matrix X (one row per
// pose where the cell is visible, values on the 0..255 scale) is reduced to a mean, D x k
// eigenvectors V and M x k projections G, with k chosen per cell by the eigen ratio (Eq. 13).
// Synthesis inverts it: R = G V^T + mean (Eq. 15), row m being pose m.
//
// D is whatever length the cell's colour vector has (YCrCb with subsampled chroma, so not
// necessarily 3N); nothing here assumes a layout inside a row.
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"

namespace er {

enum class MeanMode : std::uint8_t {
  kScalar = 0,    // the paper's Eq. 10: one value E, the average of every entry of X
  kPerTexel = 1,  // one mean per column (texel and band): removes the cell's texture itself
};
const char* MeanModeName(MeanMode m);
// "scalar" | "per-texel"; throws er::Error on anything else.
MeanMode ParseMeanMode(const std::string& name);

// Which Gram matrix is decomposed. Both give the same eigenvalues (the non-zero ones) and the
// same V; the smaller one is cheaper by (max/min)^2.
enum class GramRoute : std::uint8_t {
  kAuto = 0,   // the smaller of the two
  kPoses = 1,  // Xa Xa^T (M x M), then V = Xa^T U / sqrt(lambda)
  kValues = 2, // Xa^T Xa (D x D), the paper's Q of Eq. 11
};

// How the Gram matrix is decomposed.
enum class EigenSolver : std::uint8_t {
  kLeading = 0,  // only the k leading eigenpairs (leading_eigen.h): ~5x faster at M = 120
  kFull = 1,     // Eigen's SelfAdjointEigenSolver: every eigenpair (the cross-check)
};

struct EigenOptions {
  // Eq. 13's threshold T: the smallest k whose eigenvalues sum to at least T of the total.
  double eigenratio = 0.999;
  // Upper bound on k; 0 means none (k is still at most min(M, D)).
  int max_k = 0;
  // Eigenvalues at or below zero_eigen_rel * lambda_max are numerically zero and never kept, so
  // a rank-r matrix gives k <= r. Double Gram rounding is ~1e-15 relative; 1e-9 leaves margin.
  double zero_eigen_rel = 1e-9;
  // Mean removed before the decomposition.
  MeanMode mean = MeanMode::kPerTexel;
  // Gram matrix to decompose; kAuto picks the smaller.
  GramRoute route = GramRoute::kAuto;
  // Decomposition; both give the same k, eigenvalues and V to rounding.
  EigenSolver solver = EigenSolver::kLeading;
  // Return all min(M, D) eigenvalues (Figure 4 style reports), not only the leading ones.
  bool all_eigenvalues = false;
  // List at least this many leading eigenvalues (clamped to min(M, D)): Figure 4's first d
  // dimensions without the whole spectrum's bisection; 0 = only the first k + 1.
  int list_eigenvalues = 0;

  Status Check() const;
};

// The stored form of one cell: what the model file keeps and synthesis needs.
struct CellBasis {
  std::vector<float> mean;  // 1 value (scalar mean) or D values (per-texel mean)
  Eigen::MatrixXf V;        // D x k, orthonormal columns, eigenvalues descending
  Eigen::MatrixXf G;        // M x k, G = Xa V

  int rows() const { return static_cast<int>(G.rows()); }
  int dims() const { return static_cast<int>(V.rows()); }
  int k() const { return static_cast<int>(V.cols()); }
};

struct CellEigenResult {
  CellBasis basis;
  // Eigenvalues of the Gram matrix, descending, negatives (rounding) clamped to 0: all min(M, D)
  // with kFull or all_eigenvalues, else the first max(k + 1, list_eigenvalues) (or fewer when
  // that is all there are).
  std::vector<double> eigenvalues;
  // Sum of all eigenvalues (the trace of the Gram matrix): the denominator of Eq. 13.
  double total = 0.0;
  // Eq. 13's ratio at the chosen k (1 for a cell with no variation).
  double ratio = 1.0;
};

// Decomposes one cell. X is M x D (M, D >= 1). Throws er::Error on bad options or sizes.
CellEigenResult CompressCell(const Eigen::Ref<const Eigen::MatrixXf>& X, const EigenOptions& options);

// The smallest k meeting Eq. 13 under the options' limits, from descending eigenvalues; `total`
// is the sum of all of them. `eigenvalue(i)` gives the i-th largest (computed on demand) and
// is called for i = 0, 1, ... only as far as needed.
int ChooseK(const std::function<double(int)>& eigenvalue, int count, double total,
            const EigenOptions& options);
// The same over a complete descending list.
int ChooseK(std::span<const double> eigenvalues_desc, const EigenOptions& options);

// R = G V^T + mean: M x D, row m = pose m.
Eigen::MatrixXf Synthesize(const CellBasis& basis);
// One row from any coefficients g (k values): a captured pose's G row or an interpolated one.
void SynthesizeRow(const CellBasis& basis, std::span<const float> g, std::span<float> out);

}  // namespace er
