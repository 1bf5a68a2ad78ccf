#pragma once
// Everything the simulated devices share: one clock, one GPIO chip, the table mechanics and the
// virtual scene. The factory makes one per rig when any device's backend is "sim"; tests may make
// one directly to drive the button or inject faults.
#include <memory>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/sim/scene.h"
#include "hal/sim/sim_gpio.h"
#include "hal/sim/sim_table.h"

namespace er::hal::sim {

struct SimWorld {
  SimWorld(const RigConfig& config, Clock& clock);

  const RigConfig& config;
  Clock& clock;
  SimGpioChip chip;
  SimTable table;
  std::shared_ptr<const Scene> scene;   // built once: generated object or the configured OBJ

  // True when the light with this id (or the laser) is switched on, read off the chip.
  bool LightOn(int light_id) const;
  bool LaserOn() const;
};

}  // namespace er::hal::sim
