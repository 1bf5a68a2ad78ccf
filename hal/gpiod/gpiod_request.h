#pragma once
// The pure half of the libgpiod adapters (libgpiod 1.6 in gpiod_line.cpp, libgpiod 2 in
// gpiod2_line.cpp): how a LineConfig becomes a line request, where a chip name points, and which
// clock an edge timestamp came from. No libgpiod types here, so this is tested on machines with no
// GPIO chip (CI) and built the same against either library.
#include <string>

#include "common/clock.h"
#include "common/rig_config.h"

namespace er::hal::gpiod_backend {

// How to find a chip: by its device node, or by its label (libgpiod 2 opens paths only; its
// adapter looks the label up among /dev/gpiochip*).
enum class ChipLookup { kPath, kLabel };
struct ChipLocation {
  std::string device;  // "/dev/gpiochip0" or a chip label
  ChipLookup how = ChipLookup::kPath;
  bool operator==(const ChipLocation&) const = default;
};

// "gpiochip0", "0" and "/dev/gpiochip0" name a device node; anything else is a chip label
// (e.g. "pinctrl-bcm2711"), which is how Raspberry Pi docs name the header's chip.
ChipLocation ResolveChip(const std::string& chip);

enum class LineBias { kAsIs, kPullUp, kPullDown, kDisabled };

// A line request in the terms both libraries share.
struct LineRequestSpec {
  std::string consumer;
  bool output = true;               // else an input with both-edge events (the drivers want events)
  bool active_low = false;
  LineBias bias = LineBias::kAsIs;  // inputs only: the kernel rejects bias on push-pull outputs
};
LineRequestSpec MakeLineRequest(const LineConfig& config, const std::string& consumer);

// Kernels before 5.7 stamp line events with CLOCK_REALTIME, later ones with CLOCK_MONOTONIC;
// returns the stamp on CLOCK_MONOTONIC either way, by the clock it lies closer to.
Nanos EventTimeToMonotonic(Nanos event_ns, Nanos monotonic_now, Nanos realtime_now);

// "gpiochip0 line 17" or "gpiochip0 line \"GPIO17\"", for messages.
std::string DescribeLine(const LineConfig& config);

}  // namespace er::hal::gpiod_backend
