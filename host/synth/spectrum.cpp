#include "host/synth/spectrum.h"

#include <algorithm>
#include <cmath>

#include "common/status.h"

namespace er {

SpectrumAccumulator::SpectrumAccumulator(int max_dims)
    : max_dims_(max_dims), ratio_sum_(static_cast<std::size_t>(std::max(0, max_dims)), 0.0),
      residual_sum_(static_cast<std::size_t>(std::max(0, max_dims)), 0.0) {
  if (max_dims < 1) throw Error("spectrum: max_dims must be >= 1", Code::kInvalidArgument);
}

void SpectrumAccumulator::Add(const CompressResult& r) {
  for (const CellResult& c : r.cells) {
    const std::size_t M = static_cast<std::size_t>(c.basis.rows()), D = static_cast<std::size_t>(c.basis.dims());
    const std::size_t rank = std::min(M, D);
    const bool complete = c.eigenvalues.size() >= rank;
    // A truncated list serves when it covers every plotted d and the cell's k; the rest of the
    // spectrum is then known only through its sum (eigen_total, the Gram matrix's trace).
    if (M == 0 || D == 0 ||
        (!complete && (c.eigenvalues.size() < std::min(rank, static_cast<std::size_t>(max_dims_)) ||
                       c.eigenvalues.size() < static_cast<std::size_t>(c.basis.k())))) {
      ++skipped_;
      continue;
    }
    double total = 0;
    if (complete) {
      for (double l : c.eigenvalues) total += std::max(0.0, l);
    } else {
      total = std::max(0.0, c.eigen_total);
    }
    ++cells_;
    values_ += static_cast<double>(M * D);
    residual0_ += total;
    double kept = 0;
    for (int d = 1; d <= max_dims_; ++d) {
      if (static_cast<std::size_t>(d) <= c.eigenvalues.size()) kept += std::max(0.0, c.eigenvalues[d - 1]);
      const double rest = std::max(0.0, total - kept);
      ratio_sum_[d - 1] += total > 0 ? std::min(1.0, kept / total) : 1.0;
      residual_sum_[d - 1] += rest;
    }
    double at_k = 0;
    for (int i = 0; i < c.basis.k() && static_cast<std::size_t>(i) < c.eigenvalues.size(); ++i)
      at_k += std::max(0.0, c.eigenvalues[i]);
    residual_k_ += std::max(0.0, total - at_k);
  }
}

nlohmann::json SpectrumAccumulator::Summary() const {
  nlohmann::json j;
  auto rms = [&](double residual) { return values_ > 0 ? std::sqrt(residual / values_) : 0.0; };
  std::vector<int> dims;
  std::vector<double> ratio, error;
  for (int d = 1; d <= max_dims_; ++d) {
    dims.push_back(d);
    ratio.push_back(cells_ ? ratio_sum_[d - 1] / static_cast<double>(cells_) : 0.0);
    error.push_back(rms(residual_sum_[d - 1]));
  }
  j["dims"] = dims;
  j["eigen_ratio"] = ratio;
  j["rms_error"] = error;
  j["rms_error_at_0"] = rms(residual0_);
  j["rms_error_at_k"] = rms(residual_k_);
  j["cells"] = cells_;
  j["cells_skipped"] = skipped_;
  j["values"] = values_;
  j["note"] = "eigen_ratio: Eq. 13 at d, mean over cells; rms_error: sqrt(sum over cells of the "
              "eigenvalues beyond d / sum of M*D), 0..255, exact for the cells' own samples";
  return j;
}

nlohmann::json SpectrumSummary(const CompressResult& r, int max_dims) {
  SpectrumAccumulator a(max_dims);
  a.Add(r);
  return a.Summary();
}

}  // namespace er
