#pragma once
// A digital line: one GPIO line, real (libgpiod) or simulated. Values are logical: active_low is
// handled by the backend, so `true` always means "asserted".
#include <string>

#include "common/clock.h"
#include "common/status.h"

namespace er::hal {

class DigitalOutput {
 public:
  virtual ~DigitalOutput() = default;
  virtual Status Set(bool value) = 0;
  virtual std::string Name() const = 0;
};

struct Edge {
  bool rising = true;     // the line became asserted
  Nanos timestamp = 0;    // CLOCK_MONOTONIC (kernel timestamp on gpiod)
};

class DigitalInput {
 public:
  virtual ~DigitalInput() = default;
  virtual Status Read(bool& value) = 0;
  // Waits up to `timeout` for the next edge; kTimeout when none came.
  virtual Status WaitEdge(Nanos timeout, Edge& out) = 0;
  virtual std::string Name() const = 0;
};

}  // namespace er::hal
