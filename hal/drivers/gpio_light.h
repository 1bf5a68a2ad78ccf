#pragma once
// A light or laser on one digital output line.
#include <atomic>
#include <memory>

#include "common/clock.h"
#include "hal/digital_line.h"
#include "hal/light.h"

namespace er::hal {

class GpioLight final : public Light {
 public:
  GpioLight(std::unique_ptr<DigitalOutput> line, Clock& clock)
      : line_(std::move(line)), clock_(clock) {}
  // `switched_ns` is read after the line changed, so no exposure that started earlier can
  // claim to have seen the new state.
  Status Set(bool on, Nanos& switched_ns) override;
  bool IsOn() const override { return on_.load(); }

 private:
  std::unique_ptr<DigitalOutput> line_;
  Clock& clock_;
  std::atomic<bool> on_{false};
};

}  // namespace er::hal
