#pragma once
// Frame sequence numbers from a camera driver (V4L2 buffer, libcamera FrameMetadata): 32-bit,
// restarting at 0 with each stream. Extends them to 64 bits and counts the frames dropped.
#include <cstdint>

namespace er::hal {

class SequenceTracker {
 public:
  // Call when the stream (re)starts: the next sequence is the first of a new stream.
  void Restart();
  // The 64-bit sequence of this frame, increasing across wraps and restarts; `dropped` = frames
  // missing since the previous one (at the first frame of a stream: those before it).
  std::int64_t Next(std::uint32_t device_sequence, std::int64_t& dropped);
  std::int64_t total_dropped() const { return total_dropped_; }

 private:
  bool have_last_ = false;
  std::uint32_t last_ = 0;
  std::int64_t base_ = 0;       // 64-bit value of device sequence 0 of this stream
  std::int64_t extended_ = -1;  // the last value returned
  std::int64_t total_dropped_ = 0;
};

}  // namespace er::hal
