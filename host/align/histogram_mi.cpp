#include "host/align/histogram_mi.h"

#include <algorithm>
#include <cmath>

namespace er {

JointHistogram::JointHistogram(int bins, float u_min, float u_max)
    : bins_(bins), u_min_(u_min), u_scale_(u_max > u_min ? bins / (u_max - u_min) : 1.0f),
      h_(static_cast<std::size_t>(bins) * bins, 0.0) {}

void JointHistogram::Clear() {
  std::fill(h_.begin(), h_.end(), 0.0);
  total_ = 0;
}

void JointHistogram::Add(float u, float v) {
  const int iu = std::clamp(static_cast<int>((u - u_min_) * u_scale_), 0, bins_ - 1);
  // Bin centres at k + 0.5: split the unit weight between the two nearest.
  const float fv = std::clamp(v, 0.0f, 1.0f) * bins_ - 0.5f;
  const int v0 = static_cast<int>(std::floor(fv));
  const float a = fv - v0;
  double* row = h_.data() + static_cast<std::size_t>(iu) * bins_;
  row[std::clamp(v0, 0, bins_ - 1)] += 1 - a;
  row[std::clamp(v0 + 1, 0, bins_ - 1)] += a;
  total_ += 1;
}

double JointHistogram::MutualInformation() const {
  if (total_ <= 0) return 0;
  std::vector<double> pu(bins_, 0.0), pv(bins_, 0.0);
  for (int i = 0; i < bins_; ++i)
    for (int j = 0; j < bins_; ++j) {
      const double p = h_[static_cast<std::size_t>(i) * bins_ + j];
      pu[i] += p;
      pv[j] += p;
    }
  double mi = 0;
  for (int i = 0; i < bins_; ++i) {
    if (pu[i] <= 0) continue;
    for (int j = 0; j < bins_; ++j) {
      const double p = h_[static_cast<std::size_t>(i) * bins_ + j];
      if (p <= 0) continue;
      mi += p * std::log(p * total_ / (pu[i] * pv[j]));
    }
  }
  return mi / total_;
}

}  // namespace er
