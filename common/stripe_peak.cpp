#include "common/stripe_peak.h"

#include <algorithm>
#include <cstddef>
#include <limits>

namespace er {

bool FindStripePeak(const float* values, int n, int stride, double threshold, int window,
                    double& pos, double& peak) {
  int best = -1;
  float best_v = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < n; ++i) {
    const float v = values[static_cast<std::size_t>(i) * stride];
    if (v > best_v) {
      best_v = v;
      best = i;
    }
  }
  if (best < 0 || best_v < threshold) return false;
  const double floor = 0.5 * threshold;
  double sw = 0, swx = 0;
  for (int i = std::max(0, best - window); i <= std::min(n - 1, best + window); ++i) {
    const double w = values[static_cast<std::size_t>(i) * stride] - floor;
    if (w <= 0) continue;
    sw += w;
    swx += w * i;
  }
  if (sw <= 0) return false;
  pos = swx / sw;
  peak = best_v;
  return true;
}

}  // namespace er
