#include "common/stripe_peak.h"

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <vector>

namespace er {
namespace {

struct Candidate {
  int at = 0;      // the sample the window centres on
  float value = 0;
};

// Local maxima at or above the threshold; a plateau of equal values is one, at its middle.
std::vector<Candidate> LocalMaxima(const float* values, int n, int stride, double threshold) {
  auto v = [&](int i) { return values[static_cast<std::size_t>(i) * stride]; };
  std::vector<Candidate> out;
  for (int i = 0; i < n;) {
    int j = i;
    while (j + 1 < n && v(j + 1) == v(i)) ++j;  // [i, j]: a run of equal values
    const bool rises = i == 0 || v(i - 1) < v(i);
    const bool falls = j == n - 1 || v(j + 1) < v(i);
    if (rises && falls && v(i) >= threshold) out.push_back({(i + j) / 2, v(i)});
    i = j + 1;
  }
  return out;
}

// The centre of mass of (value - threshold / 2) within the window around `at`; false when nothing
// is above the floor.
bool Centroid(const float* values, int n, int stride, double threshold, int window, int at, double& pos) {
  const double floor = 0.5 * threshold;
  double sw = 0, swx = 0;
  for (int i = std::max(0, at - window); i <= std::min(n - 1, at + window); ++i) {
    const double w = values[static_cast<std::size_t>(i) * stride] - floor;
    if (w <= 0) continue;
    sw += w;
    swx += w * i;
  }
  if (sw <= 0) return false;
  pos = swx / sw;
  return true;
}

}  // namespace

int FindStripePeaks(const float* values, int n, int stride, double threshold, int window, int max_peaks,
                    double* pos, double* peak) {
  if (n <= 0 || max_peaks <= 0) return 0;
  std::vector<Candidate> c = LocalMaxima(values, n, stride, threshold);
  // Brightest first; on equal values the first in the row, so the choice does not depend on sort order.
  std::stable_sort(c.begin(), c.end(), [](const Candidate& a, const Candidate& b) { return a.value > b.value; });
  std::vector<Candidate> kept;
  for (const Candidate& k : c) {
    if (static_cast<int>(kept.size()) == max_peaks) break;
    bool apart = true;
    for (const Candidate& q : kept) apart = apart && std::abs(k.at - q.at) > 2 * window;
    if (apart) kept.push_back(k);
  }
  std::sort(kept.begin(), kept.end(), [](const Candidate& a, const Candidate& b) { return a.at < b.at; });
  int found = 0;
  for (const Candidate& k : kept) {
    if (!Centroid(values, n, stride, threshold, window, k.at, pos[found])) continue;
    peak[found] = k.value;
    ++found;
  }
  return found;
}

bool FindStripePeak(const float* values, int n, int stride, double threshold, int window,
                    double& pos, double& peak) {
  return FindStripePeaks(values, n, stride, threshold, window, 1, &pos, &peak) == 1;
}

}  // namespace er
