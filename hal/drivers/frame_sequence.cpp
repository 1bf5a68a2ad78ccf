#include "hal/drivers/frame_sequence.h"

namespace er::hal {

void SequenceTracker::Restart() {
  if (extended_ >= 0) base_ = extended_ + 1;
  have_last_ = false;
}

std::int64_t SequenceTracker::Next(std::uint32_t seq, std::int64_t& dropped) {
  if (!have_last_) {
    dropped = seq;  // a stream's first frame is sequence 0
    extended_ = base_ + seq;
  } else {
    const std::uint32_t delta = seq - last_;  // modulo 2^32, so a wrap counts forward
    dropped = delta == 0 ? 0 : static_cast<std::int64_t>(delta) - 1;
    extended_ += delta;
  }
  have_last_ = true;
  last_ = seq;
  total_dropped_ += dropped;
  return extended_;
}

}  // namespace er::hal
