#include "hal/gpiod/gpiod_request.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace er::hal::gpiod_backend {
namespace {

bool AllDigits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

}  // namespace

ChipLocation ResolveChip(const std::string& chip) {
  if (!chip.empty() && chip.front() == '/') return {chip, ChipLookup::kPath};
  if (AllDigits(chip)) return {"/dev/gpiochip" + chip, ChipLookup::kPath};
  if (chip.rfind("gpiochip", 0) == 0 && AllDigits(chip.substr(8)))
    return {"/dev/" + chip, ChipLookup::kPath};
  return {chip, ChipLookup::kLabel};
}

LineRequestSpec MakeLineRequest(const LineConfig& config, const std::string& consumer) {
  LineRequestSpec req;
  req.consumer = consumer;
  req.output = config.direction == "output";
  req.active_low = config.active_low;
  if (!req.output) {
    if (config.bias == "pull-up") req.bias = LineBias::kPullUp;
    if (config.bias == "pull-down") req.bias = LineBias::kPullDown;
    if (config.bias == "disable") req.bias = LineBias::kDisabled;
  }
  return req;
}

Nanos EventTimeToMonotonic(Nanos event_ns, Nanos monotonic_now, Nanos realtime_now) {
  if (std::llabs(event_ns - realtime_now) < std::llabs(event_ns - monotonic_now))
    return event_ns - (realtime_now - monotonic_now);
  return event_ns;
}

std::string DescribeLine(const LineConfig& config) {
  const std::string chip = config.chip.empty() ? "any chip" : config.chip;
  if (!config.line_name.empty()) return chip + " line \"" + config.line_name + "\"";
  return chip + " line " + std::to_string(config.offset);
}

}  // namespace er::hal::gpiod_backend
