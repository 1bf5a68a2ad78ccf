#pragma once
// The start/abort button, debounced: a short press starts the default sequence, a long press
// aborts.
#include "common/clock.h"
#include "common/status.h"

namespace er::hal {

enum class Press { kShort, kLong };

class Button {
 public:
  virtual ~Button() = default;
  // Waits up to `timeout` for a complete press; kTimeout when none.
  virtual Status WaitPress(Nanos timeout, Press& out) = 0;
};

}  // namespace er::hal
