#pragma once
// Everything the simulated devices share: one clock, one GPIO chip, the table mechanics and the
// virtual scene. The factory makes one per rig when any device's backend is "sim"; tests may make
// one directly to drive the button or inject faults, and hand it to OpenRigDevices.
#include <atomic>
#include <memory>
#include <string>

#include "common/clock.h"
#include "common/rig_config.h"
#include "common/status.h"
#include "hal/digital_line.h"
#include "hal/sim/scene.h"
#include "hal/sim/sim_gpio.h"
#include "hal/sim/sim_table.h"

namespace er::hal::sim {

struct SimWorld {
  // Builds the chip (every "sim" input at its deasserted level), the table and the scene. A
  // scene that cannot be built leaves `scene` null and says why in `scene_status`; prefer Create.
  SimWorld(const RigConfig& config, Clock& clock);
  // As the constructor, failing with MakeScene's Status.
  static Status Create(const RigConfig& config, Clock& clock, std::shared_ptr<SimWorld>& out);

  const RigConfig& config;   // must outlive the world
  Clock& clock;
  SimGpioChip chip;
  SimTable table;
  std::shared_ptr<const Scene> scene;   // built once: generated object or the configured OBJ
  Status scene_status;
  // The calibration board's tilt index while it stands on the table (the object is off it
  // then); -1 before the person first props it. The simulated person (sim.board) props it at
  // the next tilt each time the button's LED comes on, and presses the button
  // sim.board.press_after_s later.
  std::atomic<int> board_tilt{-1};
  // What the person has set up (sim.person): kNone while the object stands on the table.
  std::atomic<Subject> setup{Subject::kNone};

  // True when the light with this id (or the laser on line `line`) is switched on, read off the
  // chip.
  bool LightOn(int light_id) const;
  bool LaserOn(const std::string& line) const;
  // True when any laser of $.range_scanner.lasers or $.sim.lasers is on.
  bool AnyLaserOn() const;

  // Opens the config line `key` (a "sim" line of $.lines) on the chip with its active_low.
  Status OpenOutput(const std::string& key, std::unique_ptr<DigitalOutput>& out);
  Status OpenInput(const std::string& key, std::unique_ptr<DigitalInput>& out);
  // Drives the config input line `key` to the logical value at time t (tests: the button).
  Status DriveLine(const std::string& key, bool asserted, Nanos t);
  // Logical value of the config line `key` (output or input); false when it is not a sim line.
  bool LineAsserted(const std::string& key) const;

 private:
  void StartPerson();
  bool led_on_ = false;  // the button LED's last logical level, as the person saw it
  std::size_t requests_ = 0;  // how often the LED has asked
};

}  // namespace er::hal::sim
