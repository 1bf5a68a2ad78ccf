#pragma once
// The data of the paper's Figure 4 from the cells' own eigenvalues: per number of dimensions d,
// the eigen ratio (Eq. 13) averaged over cells and the RMS error per value (0..255) that keeping
// d dimensions leaves. The paper's Figure 4 plots the error per pixel of synthesised images; here
// the error is the RMS implied by the discarded eigenvalues (sum of eigenvalues beyond d = the
// squared residual of the rank-d reconstruction), which is exact for the cells' own samples
// (imputed values included) and leaves out what synthesis adds (filtering, silhouettes).
//
// Needs CompressOptions::keep_eigenvalues = true and either every cell's complete eigenvalue
// list (EigenOptions::all_eigenvalues) or its first max_dims (EigenOptions::list_eigenvalues =
// max_dims, with the total from CellResult::eigen_total: what etex compress stores). Cells whose
// list is shorter than that are skipped and counted ("cells_skipped").
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/eigen/compress_cells.h"

namespace er {

// Sums over batches (RunCompressJob compresses cells batch by batch).
class SpectrumAccumulator {
 public:
  explicit SpectrumAccumulator(int max_dims = 30);
  void Add(const CompressResult& r);
  // {"dims": [1..max_dims], "eigen_ratio": [...], "rms_error": [...], "rms_error_at_0",
  //  "rms_error_at_k" (at each cell's chosen k), "cells", "cells_skipped", "values", "note"}.
  nlohmann::json Summary() const;

 private:
  int max_dims_;
  std::vector<double> ratio_sum_;     // per d: sum over cells of Eq. 13 at d
  std::vector<double> residual_sum_;  // per d: sum over cells of the eigenvalues beyond d
  double residual0_ = 0, residual_k_ = 0, values_ = 0;
  std::uint64_t cells_ = 0, skipped_ = 0;
};

nlohmann::json SpectrumSummary(const CompressResult& r, int max_dims = 30);

}  // namespace er
