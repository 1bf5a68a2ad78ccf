#pragma once
// Buffer timestamps, without a device (sequence numbers: hal/drivers/frame_sequence.h).
#include <cstdint>
#include <optional>
#include <vector>

#include "common/clock.h"

namespace er::hal::v4l2 {

// What a dequeued buffer says about its time.
struct BufferTime {
  std::int64_t timestamp_ns = 0;  // v4l2_buffer.timestamp as nanoseconds
  std::uint32_t flags = 0;        // v4l2_buffer.flags (TIMESTAMP_* and TSTAMP_SRC_* bits)
  Nanos dequeued_ns = 0;          // CLOCK_MONOTONIC when DQBUF returned it
};

// The CLOCK_MONOTONIC start of exposure, never later than the true one (the sequencer throws
// away frames whose exposure began before the table settled, so an error must err early):
// - a MONOTONIC timestamp from the start of exposure (TSTAMP_SRC_SOE) is the answer itself;
// - a MONOTONIC end-of-frame timestamp (TSTAMP_SRC_EOF) minus the exposure and one frame
//   interval (the sensor's readout takes at most a frame interval);
// - any other clock: the dequeue time, treated as end of frame the same way.
// `exact` says whether it came straight from an SOE timestamp.
Nanos ExposureStartNs(const BufferTime& t, double exposure_us, Nanos frame_interval_ns,
                      bool* exact = nullptr);

// A frame interval as V4L2 gives it (v4l2_fract): numerator / denominator seconds.
struct Fraction {
  std::uint32_t numerator = 0;
  std::uint32_t denominator = 1;
  double Seconds() const { return denominator ? static_cast<double>(numerator) / denominator : 0; }
};

// The frame interval to set (VIDIOC_S_PARM) among those the device offers
// (VIDIOC_ENUM_FRAMEINTERVALS): the shortest that still holds the whole exposure, as a driver
// left at its default may run a faster rate that cuts the exposure short or a slower one that
// makes every stop wait; the longest when none holds it. nullopt when the device lists none.
std::optional<Fraction> ChooseFrameInterval(double exposure_us, const std::vector<Fraction>& offered);

}  // namespace er::hal::v4l2
