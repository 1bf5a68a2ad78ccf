#pragma once
// Compresses many cells, each in its own eigenspace, in parallel over a small thread pool. Every
// cell is an independent job whose result lands in its own slot and the summary is summed in
// cell order afterwards, so results are bit-identical whatever the thread count.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"
#include "host/eigen/cell_eigen.h"

namespace er {

struct CellInput {
  std::uint32_t cell_id = 0;
  std::vector<std::uint32_t> poses;  // M pose indices, one per row of X
  Eigen::MatrixXf X;                 // M x D samples, 0..255 scale
  int texels = 0;                    // N, for Eq. 14's 3N (0: use D / 3)
};

struct CompressOptions {
  // Per-cell decomposition: threshold, mean mode, limits.
  EigenOptions eigen;
  // Worker threads; 0 = std::thread::hardware_concurrency().
  int threads = 0;
  // Synthesise every cell back and measure the error against X (costs about one more GEMM).
  bool measure_error = true;
  // Keep each cell's full eigenvalue list in the result (for Figure 4 style reports).
  bool keep_eigenvalues = false;

  Status Check() const;
};

struct CellResult {
  CellBasis basis;
  std::vector<double> eigenvalues;  // only with keep_eigenvalues
  double eigen_total = 0.0;         // sum of all eigenvalues (Eq. 13's denominator), with keep_eigenvalues
  double ratio = 1.0;               // Eq. 13 at the chosen k
  double abs_error_sum = 0.0;       // sum |R - X| over the cell (with measure_error)
  double sq_error_sum = 0.0;        // sum (R - X)^2
  double max_abs_error = 0.0;
};

struct CompressSummary {
  std::size_t cells = 0;
  double avg_k = 0.0;
  // Eq. 14 inverted (larger is better): sum 3MN / sum k(M + 3N), N = texels per cell.
  double compression_ratio = 0.0;
  // The same over the real vector length D: sum MD / sum k(M + D).
  double compression_ratio_d = 0.0;
  double error_per_value = 0.0;  // mean |R - X| over every value of every cell (0..255 scale)
  double rms_error = 0.0;
  double max_abs_error = 0.0;
  double seconds = 0.0;          // wall time of the decomposition
  int threads = 0;
};

struct CompressResult {
  std::vector<CellResult> cells;  // same order as the input
  CompressSummary summary;
};

CompressResult CompressCells(std::span<const CellInput> cells, const CompressOptions& options);

}  // namespace er
