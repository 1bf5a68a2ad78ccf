#include "hal/v4l2/v4l2_timing.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>

namespace er::hal::v4l2 {

Nanos ExposureStartNs(const BufferTime& t, double exposure_us, Nanos frame_interval_ns,
                      bool* exact) {
  const bool monotonic =
      (t.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  const bool soe = (t.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
  if (exact) *exact = monotonic && soe;
  if (monotonic && soe) return t.timestamp_ns;
  const Nanos end = monotonic ? t.timestamp_ns : t.dequeued_ns;
  const Nanos exposure = static_cast<Nanos>(std::llround(std::max(0.0, exposure_us) * 1e3));
  return end - exposure - std::max<Nanos>(0, frame_interval_ns);
}

std::optional<Fraction> ChooseFrameInterval(double exposure_us,
                                            const std::vector<Fraction>& offered) {
  std::optional<Fraction> best, longest;
  const double exposure_s = exposure_us * 1e-6;
  for (const Fraction& f : offered) {
    if (f.numerator == 0 || f.denominator == 0) continue;
    if (!longest || f.Seconds() > longest->Seconds()) longest = f;
    if (f.Seconds() >= exposure_s && (!best || f.Seconds() < best->Seconds())) best = f;
  }
  return best ? best : longest;
}

}  // namespace er::hal::v4l2
