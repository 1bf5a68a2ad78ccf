#pragma once
// The guest GPIO tests' line configuration: a libgpiod line of the guest's gpio-sim chip.
#include <string>

#include "common/rig_config.h"

namespace er::guest {

inline LineConfig GpiodLine(const std::string& chip, int offset, const std::string& direction) {
  LineConfig l;
  l.backend = "gpiod";
  l.chip = chip;
  l.offset = offset;
  l.direction = direction;
  return l;
}

}  // namespace er::guest
