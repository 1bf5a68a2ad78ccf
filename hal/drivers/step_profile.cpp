#include "hal/drivers/step_profile.h"

#include <algorithm>
#include <cmath>

namespace er::hal {

std::vector<Nanos> TrapezoidStepTimes(long long n, double max_steps_per_s,
                                      double accel_steps_per_s2) {
  std::vector<Nanos> times;
  if (n <= 0 || max_steps_per_s <= 0 || accel_steps_per_s2 <= 0) return times;
  const double a = accel_steps_per_s2;
  const double total = static_cast<double>(n);
  // Distance spent accelerating; a short move peaks halfway.
  const double s_acc = std::min(max_steps_per_s * max_steps_per_s / (2 * a), total / 2);
  const double v_peak = std::sqrt(2 * a * s_acc);
  const double t_acc = v_peak / a;
  const double t_total = 2 * t_acc + (total - 2 * s_acc) / v_peak;
  times.reserve(static_cast<std::size_t>(n));
  for (long long i = 1; i <= n; ++i) {
    const double s = static_cast<double>(i);
    double t;
    if (s <= s_acc) {
      t = std::sqrt(2 * s / a);
    } else if (s <= total - s_acc) {
      t = t_acc + (s - s_acc) / v_peak;
    } else {
      t = t_total - std::sqrt(2 * std::max(0.0, total - s) / a);
    }
    times.push_back(static_cast<Nanos>(std::llround(t * 1e9)));
  }
  return times;
}

std::vector<Nanos> ConstantStepTimes(long long n, double steps_per_s) {
  std::vector<Nanos> times;
  if (n <= 0 || steps_per_s <= 0) return times;
  times.reserve(static_cast<std::size_t>(n));
  for (long long i = 1; i <= n; ++i)
    times.push_back(static_cast<Nanos>(std::llround(static_cast<double>(i) / steps_per_s * 1e9)));
  return times;
}

}  // namespace er::hal
