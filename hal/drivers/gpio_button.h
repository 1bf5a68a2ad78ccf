#pragma once
// A push button on one digital input line, debounced in software: an edge only counts once the
// line still shows its new level debounce_ms later (bounces in between are dropped). A press is
// assert then release; held for long_press_ms or more it is kLong, reported as soon as that much
// time has passed even while the button is still held.
#include <memory>
#include <optional>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/button.h"
#include "hal/digital_line.h"

namespace er::hal {

class GpioButton final : public Button {
 public:
  GpioButton(const ButtonConfig& config, std::unique_ptr<DigitalInput> line, Clock& clock);
  Status WaitPress(Nanos timeout, Press& out) override;

 private:
  // The next edge due by `deadline` (one put back first); kTimeout when none.
  Status NextEdgeBy(Nanos deadline, Edge& out);
  // True when the line still reads `level` debounce_ms after an edge at t; drops the bounces.
  Status Settled(Nanos t, bool level, bool& settled);

  std::unique_ptr<DigitalInput> line_;
  Clock& clock_;
  Nanos debounce_ns_;
  Nanos long_press_ns_;
  std::optional<Edge> pending_;  // read past the debounce window, not yet handled
};

}  // namespace er::hal
