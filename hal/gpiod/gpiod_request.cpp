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
  if (!chip.empty() && chip.front() == '/') return {chip, ::gpiod::chip::OPEN_BY_PATH};
  if (AllDigits(chip)) return {"/dev/gpiochip" + chip, ::gpiod::chip::OPEN_BY_PATH};
  if (chip.rfind("gpiochip", 0) == 0 && AllDigits(chip.substr(8)))
    return {"/dev/" + chip, ::gpiod::chip::OPEN_BY_PATH};
  return {chip, ::gpiod::chip::OPEN_BY_LABEL};
}

::gpiod::line_request MakeLineRequest(const LineConfig& config, const std::string& consumer) {
  ::gpiod::line_request req;
  req.consumer = consumer;
  const bool output = config.direction == "output";
  req.request_type = output ? ::gpiod::line_request::DIRECTION_OUTPUT
                            : ::gpiod::line_request::EVENT_BOTH_EDGES;
  if (config.active_low) req.flags |= ::gpiod::line_request::FLAG_ACTIVE_LOW;
  // Bias is for inputs; the kernel rejects it on outputs that are not open-drain/source.
  if (!output) {
    if (config.bias == "pull-up") req.flags |= ::gpiod::line_request::FLAG_BIAS_PULL_UP;
    if (config.bias == "pull-down") req.flags |= ::gpiod::line_request::FLAG_BIAS_PULL_DOWN;
    if (config.bias == "disable") req.flags |= ::gpiod::line_request::FLAG_BIAS_DISABLE;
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
