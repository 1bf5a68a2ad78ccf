#pragma once
// The pure half of the libgpiod 1.6 adapter: how a LineConfig becomes a line request, where a
// chip name points, and which clock an edge timestamp came from. Kept apart from the line
// classes so it can be tested on machines with no GPIO chip (CI); a libgpiod 2 backend would
// sit beside this folder with its own mapping.
#include <string>

#include <gpiod.hpp>

#include "common/clock.h"
#include "common/rig_config.h"

namespace er::hal::gpiod_backend {

// What the bindings' chip constructor takes: a device string and how to look it up.
struct ChipLocation {
  std::string device;  // "/dev/gpiochip0" or a chip label
  int how = ::gpiod::chip::OPEN_BY_PATH;
  bool operator==(const ChipLocation&) const = default;
};

// "gpiochip0", "0" and "/dev/gpiochip0" name a device node; anything else is a chip label
// (e.g. "pinctrl-bcm2711"), which is how Raspberry Pi docs name the header's chip.
ChipLocation ResolveChip(const std::string& chip);

// Direction or edge detection, active-low and bias flags, and our consumer name, from a line's
// config. Inputs always request both edges: the drivers want events.
::gpiod::line_request MakeLineRequest(const LineConfig& config, const std::string& consumer);

// Kernels before 5.7 stamp line events with CLOCK_REALTIME, later ones with CLOCK_MONOTONIC;
// returns the stamp on CLOCK_MONOTONIC either way, by the clock it lies closer to.
Nanos EventTimeToMonotonic(Nanos event_ns, Nanos monotonic_now, Nanos realtime_now);

// "gpiochip0 line 17" or "gpiochip0 line \"GPIO17\"", for messages.
std::string DescribeLine(const LineConfig& config);

}  // namespace er::hal::gpiod_backend
