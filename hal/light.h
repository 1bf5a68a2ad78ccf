#pragma once
// A light or a laser switched by a line. The switch time is returned so the sequencer can reject
// a frame whose exposure began before the change.
#include "common/clock.h"
#include "common/status.h"

namespace er::hal {

class Light {
 public:
  virtual ~Light() = default;
  virtual Status Set(bool on, Nanos& switched_ns) = 0;
  virtual bool IsOn() const = 0;
};

}  // namespace er::hal
