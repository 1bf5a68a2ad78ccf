#pragma once
// The factory: builds every device a rig-config names, each from the backend it names
// ("sim", "gpiod", "grbl", "v4l2", ...). The firmware sees only the interfaces.
#include <map>
#include <memory>
#include <vector>

#include "common/clock.h"
#include "common/rig_config.h"
#include "common/status.h"
#include "hal/button.h"
#include "hal/camera.h"
#include "hal/digital_line.h"
#include "hal/light.h"
#include "hal/range_scanner.h"
#include "hal/turntable.h"

namespace er::hal {

namespace sim {
struct SimWorld;
}

struct RigDevices {
  // Shared backend state (a simulated world, open GPIO chips) that the devices below use;
  // declared first so that it is destroyed last, after every device that refers to it.
  std::vector<std::shared_ptr<void>> backends;
  std::unique_ptr<Turntable> turntable;
  std::unique_ptr<Camera> camera;
  std::unique_ptr<RangeScanner> range_scanner;   // null when the rig has none; owns its laser
  std::map<int, std::unique_ptr<Light>> lights;  // by light id
  std::unique_ptr<Button> button;                // null when the rig has none
  std::unique_ptr<DigitalOutput> status_led;     // null when the rig has none
  std::unique_ptr<DigitalOutput> button_led;     // the button's own LED; null when none

  // Every device that may have attachments, for the end of a session.
  std::vector<Device*> AttachmentSources();
};

// The devices of the config that are not simulated, each as "$.key (backend)"; empty when the
// whole rig is simulated. A virtual clock suits only the latter: it sleeps by jumping time
// forward, so real step pulses would go out back to back.
std::vector<std::string> RealDevices(const RigConfig& config);

// What this build has of the backends that depend on optional libraries.
struct BuiltBackends {
  bool libcamera = false;     // the libcamera camera (libcamera-dev)
  bool mjpg_decoding = false; // MJPG frames (libjpeg-dev)
};
BuiltBackends ThisBuild();
// kUnsupported, naming the config key and the package to build with, when the config names a
// backend or format `built` lacks; checked before anything opens, so a board built without a
// library its rig needs says so at --check-config rather than at the first scan.
Status CheckBackendsBuilt(const RigConfig& config, const BuiltBackends& built = ThisBuild());

// Opens every configured device. Fails with the first device that cannot be opened, naming it
// and the config key it came from.
Status OpenRigDevices(const RigConfig& config, Clock& clock, RigDevices& out);
// One result per configured device, for rigd --preflight.
struct DeviceProbe {
  std::string device;  // "line step", "turntable", "camera", "light 0", ...
  std::string where;   // the config key it came from: "$.lines.step", "$.camera", ...
  Status status;
};
// Opens every configured device on its own, so that each failure is reported and not only the
// first. Each line is opened and released first; then the devices, which stay open in `out`.
std::vector<DeviceProbe> ProbeRigDevices(const RigConfig& config, Clock& clock, RigDevices& out);
// As above, with every "sim" device on a world the caller made (and its config and clock), so a
// test can press the button, inject faults and read the truth.
Status OpenRigDevices(std::shared_ptr<sim::SimWorld> world, RigDevices& out);

}  // namespace er::hal
