#include "hal/drivers/gpio_button.h"

#include <algorithm>

namespace er::hal {

GpioButton::GpioButton(const ButtonConfig& config, std::unique_ptr<DigitalInput> line,
                       Clock& clock)
    : line_(std::move(line)),
      clock_(clock),
      debounce_ns_(Ms(config.debounce_ms)),
      long_press_ns_(Ms(config.long_press_ms)) {}

Status GpioButton::NextEdgeBy(Nanos deadline, Edge& out) {
  if (pending_) {
    out = *pending_;
    pending_.reset();
    return Status::Ok();
  }
  return line_->WaitEdge(std::max<Nanos>(0, deadline - clock_.Now()), out);
}

Status GpioButton::Settled(Nanos t, bool level, bool& settled) {
  const Nanos window_end = t + debounce_ns_;
  clock_.SleepUntil(window_end);
  // Drop the bounces inside the window; keep the first edge after it.
  Edge e;
  for (;;) {
    Status s = NextEdgeBy(clock_.Now(), e);
    if (s.code() == Code::kTimeout) break;
    ER_RETURN_IF_ERROR(s);
    if (e.timestamp > window_end) {
      pending_ = e;
      break;
    }
  }
  bool now = false;
  ER_RETURN_IF_ERROR(line_->Read(now));
  settled = now == level;
  return Status::Ok();
}

Status GpioButton::WaitPress(Nanos timeout, Press& out) {
  const Nanos deadline = clock_.Now() + timeout;
  Edge e;
  // An assert that holds. Releases seen here end a press already reported (a long press is
  // reported while still held) and are skipped.
  Nanos pressed_at = 0;
  for (;;) {
    ER_RETURN_IF_ERROR(NextEdgeBy(deadline, e));
    if (!e.rising) continue;
    bool settled = false;
    ER_RETURN_IF_ERROR(Settled(e.timestamp, true, settled));
    if (settled) {
      pressed_at = e.timestamp;
      break;
    }
  }
  // Its release, or long_press_ms with none.
  for (;;) {
    Status s = NextEdgeBy(pressed_at + long_press_ns_, e);
    if (s.code() == Code::kTimeout) {
      out = Press::kLong;
      return Status::Ok();
    }
    ER_RETURN_IF_ERROR(s);
    if (e.rising) continue;
    bool settled = false;
    ER_RETURN_IF_ERROR(Settled(e.timestamp, false, settled));
    if (!settled) continue;  // a bounce while held
    out = e.timestamp - pressed_at >= long_press_ns_ ? Press::kLong : Press::kShort;
    return Status::Ok();
  }
}

}  // namespace er::hal
