#pragma once
// Digital lines on a GPIO chip through the libgpiod 1.6 C++ bindings (Debian 12). The adapter is
// thin on purpose: the bindings throw, this layer catches at every call and returns a Status that
// names the chip, the line and the errno, so nothing above the HAL ever sees an exception.
#include <memory>
#include <string>

#include "common/rig_config.h"
#include "common/status.h"
#include "hal/digital_line.h"

namespace er::hal {

// Requests the line `key` of the rig-config as an output (driven to logical 0 at once) or as an
// input with both-edge events. The line stays requested until the object is destroyed.
Status OpenGpiodOutput(const std::string& key, const LineConfig& config,
                       std::unique_ptr<DigitalOutput>& out);
Status OpenGpiodInput(const std::string& key, const LineConfig& config,
                      std::unique_ptr<DigitalInput>& out);

}  // namespace er::hal
