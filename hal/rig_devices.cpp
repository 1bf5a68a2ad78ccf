#include "hal/rig_devices.h"

#include <algorithm>
#include <functional>

#include "hal/drivers/gpio_button.h"
#include "hal/drivers/gpio_light.h"
#include "hal/drivers/line_laser_scanner.h"
#include "hal/drivers/pixel_convert.h"
#include "hal/drivers/stepper_turntable.h"
#include "hal/gpiod/gpiod_line.h"
#include "hal/grbl/grbl_turntable.h"
#include "hal/serial/libserial_port.h"
#ifdef ER_HAVE_LIBCAMERA
#include "hal/libcamera/libcamera_camera.h"
#endif
#include "hal/sim/grbl_sim.h"
#include "hal/sim/sim_camera.h"
#include "hal/sim/sim_range_scanner.h"
#include "hal/sim/sim_world.h"
#include "hal/v4l2/v4l2_camera.h"

namespace er::hal {
namespace {

// What the makers share while one rig is opened.
struct Context {
  const RigConfig& config;
  Clock& clock;
  RigDevices& out;
  std::shared_ptr<sim::SimWorld> sim;  // made on first use of a "sim" backend

  Status Sim(sim::SimWorld*& world) {
    if (!sim) {
      ER_RETURN_IF_ERROR(CheckSimOffsets());
      ER_RETURN_IF_ERROR(sim::SimWorld::Create(config, clock, sim));
      out.backends.push_back(sim);
    }
    world = sim.get();
    return Status::Ok();
  }

  // One simulated chip serves every "sim" line, so two lines must not share an offset.
  Status CheckSimOffsets() const {
    std::map<int, std::string> used;
    for (const auto& [key, line] : config.lines) {
      if (line.backend != "sim") continue;
      if (line.offset < 0)
        return {Code::kInvalidArgument, "$.lines." + key + ": a sim line needs an offset"};
      auto [it, fresh] = used.emplace(line.offset, key);
      if (!fresh)
        return {Code::kInvalidArgument, "$.lines." + key + ": sim offset " +
                                            std::to_string(line.offset) +
                                            " is also used by $.lines." + it->second};
    }
    return Status::Ok();
  }
};

Status NotBuilt(const std::string& where, const std::string& backend) {
  return {Code::kUnsupported, where + ": backend " + backend + " is not available in this build"};
}

// The backend tables: a new backend (gpiod, grbl, v4l2, libcamera) is one more entry.
template <class T>
using Maker = std::function<Status(Context&, std::unique_ptr<T>&)>;

struct LineBackend {
  std::function<Status(Context&, const std::string& key, std::unique_ptr<DigitalOutput>&)> output;
  std::function<Status(Context&, const std::string& key, std::unique_ptr<DigitalInput>&)> input;
};

const std::map<std::string, LineBackend>& LineBackends() {
  static const std::map<std::string, LineBackend> table = {
      {"sim",
       {[](Context& c, const std::string& key, std::unique_ptr<DigitalOutput>& out) {
          sim::SimWorld* w = nullptr;
          ER_RETURN_IF_ERROR(c.Sim(w));
          return w->OpenOutput(key, out);
        },
        [](Context& c, const std::string& key, std::unique_ptr<DigitalInput>& out) {
          sim::SimWorld* w = nullptr;
          ER_RETURN_IF_ERROR(c.Sim(w));
          return w->OpenInput(key, out);
        }}},
      {"gpiod",
       {[](Context& c, const std::string& key, std::unique_ptr<DigitalOutput>& out) {
          return OpenGpiodOutput(key, c.config.lines.at(key), out).Prefixed("$.lines." + key);
        },
        [](Context& c, const std::string& key, std::unique_ptr<DigitalInput>& out) {
          return OpenGpiodInput(key, c.config.lines.at(key), out).Prefixed("$.lines." + key);
        }}},
  };
  return table;
}

template <class T, class Table>
Status MakeFrom(const Table& table, const std::string& backend, const std::string& where,
                Context& c, std::unique_ptr<T>& out) {
  auto it = table.find(backend);
  if (it == table.end()) return NotBuilt(where, backend);
  return it->second(c, out).Prefixed(where);
}

const LineBackend* FindLine(Context& c, const std::string& key, Status& status) {
  auto line = c.config.lines.find(key);
  if (line == c.config.lines.end()) {
    status = {Code::kNotFound, "$.lines." + key + ": no such line"};
    return nullptr;
  }
  auto it = LineBackends().find(line->second.backend);
  if (it == LineBackends().end()) {
    status = NotBuilt("$.lines." + key, line->second.backend);
    return nullptr;
  }
  return &it->second;
}

Status OpenOutput(Context& c, const std::string& key, std::unique_ptr<DigitalOutput>& out) {
  Status s;
  const LineBackend* b = FindLine(c, key, s);
  return b ? b->output(c, key, out) : s;
}

Status OpenInput(Context& c, const std::string& key, std::unique_ptr<DigitalInput>& out) {
  Status s;
  const LineBackend* b = FindLine(c, key, s);
  return b ? b->input(c, key, out) : s;
}

Status MakeStepper(Context& c, std::unique_ptr<Turntable>& out) {
  const TurntableConfig& t = c.config.turntable;
  std::unique_ptr<DigitalOutput> step, dir, enable;
  std::unique_ptr<DigitalInput> index;
  ER_RETURN_IF_ERROR(OpenOutput(c, t.step_line, step));
  ER_RETURN_IF_ERROR(OpenOutput(c, t.dir_line, dir));
  if (!t.enable_line.empty()) ER_RETURN_IF_ERROR(OpenOutput(c, t.enable_line, enable));
  if (!t.index_line.empty()) ER_RETURN_IF_ERROR(OpenInput(c, t.index_line, index));
  out = std::make_unique<StepperTurntable>(t, std::move(step), std::move(dir), std::move(enable),
                                           std::move(index), c.clock);
  return Status::Ok();
}

// A GRBL board on turntable.port. A port "sim:grbl[?options]" starts the GRBL simulator on a
// pseudo-terminal (hal/sim/grbl_sim.h lists the options) and opens its slave end the same way,
// so the simulated board is reached through the real serial backend.
Status MakeGrbl(Context& c, std::unique_ptr<Turntable>& out) {
  const TurntableConfig& t = c.config.turntable;
  std::string path = t.port;
  if (sim::IsGrblSimSpec(t.port)) {
    sim::GrblSimOptions o;
    o.axis = std::max(0, grbl::AxisIndex(t.axis));
    // Board settings that agree with the config, so the settings check passes.
    o.steps_per_unit = static_cast<double>(t.steps_per_rev) * t.microsteps * t.gear_ratio /
                       (360.0 * t.units_per_degree);
    o.max_rate = t.max_speed_dps * t.units_per_degree * 60.0;
    o.accel = t.accel_dps2 * t.units_per_degree;
    o.homing_enabled = t.homing;
    ER_RETURN_IF_ERROR(sim::ParseGrblSimSpec(t.port, o).Prefixed("port"));
    std::unique_ptr<sim::GrblSim> board;
    ER_RETURN_IF_ERROR(sim::GrblSim::Start(o, board));
    path = board->SlavePath();
    c.out.backends.push_back(std::shared_ptr<sim::GrblSim>(std::move(board)));
  }
  SerialPortOptions so;
  so.baud = t.baud;
  std::unique_ptr<LibSerialPort> port;
  ER_RETURN_IF_ERROR(LibSerialPort::Open(path, so, port));
  GrblOptions go;
  go.reply_timeout_ms = std::min(t.grbl.reply_timeout_ms, t.timeout_ms);
  go.retries = t.grbl.retries;
  go.poll_ms = t.grbl.poll_ms;
  auto table = std::make_unique<GrblTurntable>(t, go, std::move(port), c.clock);
  ER_RETURN_IF_ERROR(table->Open());
  out = std::move(table);
  return Status::Ok();
}

const std::map<std::string, Maker<Turntable>>& TurntableBackends() {
  static const std::map<std::string, Maker<Turntable>> table = {{"stepper", MakeStepper},
                                                                {"grbl", MakeGrbl}};
  return table;
}

const std::map<std::string, Maker<Camera>>& CameraBackends() {
  static const std::map<std::string, Maker<Camera>> table = {
      {"sim", [](Context& c, std::unique_ptr<Camera>& out) {
         sim::SimWorld* w = nullptr;
         ER_RETURN_IF_ERROR(c.Sim(w));
         out = std::make_unique<sim::SimCamera>(*w);
         return Status::Ok();
       }},
      {"v4l2", [](Context& c, std::unique_ptr<Camera>& out) {
         return v4l2::V4l2Camera::Open(c.config.camera, out);
       }},
#ifdef ER_HAVE_LIBCAMERA
      {"libcamera", [](Context& c, std::unique_ptr<Camera>& out) {
         return libcam::LibcameraCamera::Open(c.config.camera, out);
       }},
#endif
  };
  return table;
}

const std::map<std::string, Maker<RangeScanner>>& ScannerBackends() {
  static const std::map<std::string, Maker<RangeScanner>> table = {
      {"sim", [](Context& c, std::unique_ptr<RangeScanner>& out) {
         sim::SimWorld* w = nullptr;
         ER_RETURN_IF_ERROR(c.Sim(w));
         out = std::make_unique<sim::SimRangeScanner>(*w);
         return Status::Ok();
       }},
      {"line-laser", [](Context& c, std::unique_ptr<RangeScanner>& out) {
         // The colour camera is made first; RigDevices destroys the scanner before it.
         if (!c.out.camera) return Status(Code::kInvalidArgument, "line-laser: the rig has no camera");
         std::vector<std::unique_ptr<DigitalOutput>> lasers;
         for (const std::string& line : c.config.range_scanner.lasers) {
           lasers.emplace_back();
           ER_RETURN_IF_ERROR(OpenOutput(c, line, lasers.back()));
         }
         const LineLaserOptions o = LineLaserOptions::FromConfig(c.config);
         ER_RETURN_IF_ERROR(o.Check());
         out = std::make_unique<LineLaserScanner>(o, *c.out.camera, std::move(lasers), c.clock);
         return Status::Ok();
       }}};
  return table;
}

Status OpenAll(Context& c) {
  const RigConfig& cfg = c.config;
  RigDevices& out = c.out;
  ER_RETURN_IF_ERROR(MakeFrom(TurntableBackends(), cfg.turntable.backend, "$.turntable", c,
                              out.turntable));
  ER_RETURN_IF_ERROR(MakeFrom(CameraBackends(), cfg.camera.backend, "$.camera", c, out.camera));
  ER_RETURN_IF_ERROR(MakeFrom(ScannerBackends(), cfg.range_scanner.backend, "$.range_scanner", c,
                              out.range_scanner));
  for (const LightConfig& l : cfg.lights) {
    std::unique_ptr<DigitalOutput> line;
    ER_RETURN_IF_ERROR(OpenOutput(c, l.line, line));
    out.lights[l.id] = std::make_unique<GpioLight>(std::move(line), c.clock);
  }
  if (!cfg.button.line.empty()) {
    std::unique_ptr<DigitalInput> line;
    ER_RETURN_IF_ERROR(OpenInput(c, cfg.button.line, line));
    out.button = std::make_unique<GpioButton>(cfg.button, std::move(line), c.clock);
  }
  if (!cfg.status_led_line.empty())
    ER_RETURN_IF_ERROR(OpenOutput(c, cfg.status_led_line, out.status_led));
  if (!cfg.button.led_line.empty())
    ER_RETURN_IF_ERROR(OpenOutput(c, cfg.button.led_line, out.button_led));
  return Status::Ok();
}

Status Open(Context& c) {
  Status s = OpenAll(c);
  if (!s.ok()) c.out = RigDevices{};  // nothing half-open survives a failure
  return s;
}

}  // namespace

std::vector<std::string> RealDevices(const RigConfig& config) {
  std::vector<std::string> real;
  for (const auto& [key, line] : config.lines)
    if (line.backend != "sim") real.push_back("$.lines." + key + " (" + line.backend + ")");
  const TurntableConfig& t = config.turntable;
  if (t.backend != "stepper" && !(t.backend == "grbl" && sim::IsGrblSimSpec(t.port)))
    real.push_back("$.turntable (" + t.backend + " on " + t.port + ")");
  if (config.camera.backend != "sim")
    real.push_back("$.camera (" + config.camera.backend + ")");
  // "line-laser" is real exactly when its camera and lines are, which are listed above.
  if (config.range_scanner.backend != "sim" && config.range_scanner.backend != "line-laser")
    real.push_back("$.range_scanner (" + config.range_scanner.backend + ")");
  return real;
}

BuiltBackends ThisBuild() {
  BuiltBackends b;
#ifdef ER_HAVE_LIBCAMERA
  b.libcamera = true;
#endif
  b.mjpg_decoding = CanConvert("MJPG");
  return b;
}

Status CheckBackendsBuilt(const RigConfig& config, const BuiltBackends& built) {
  const CameraConfig& cam = config.camera;
  if (cam.backend == "libcamera" && !built.libcamera)
    return {Code::kUnsupported, "$.camera.backend: libcamera is not in this build (install "
                                "libcamera-dev and configure the build again)"};
  if ((cam.backend == "v4l2" || cam.backend == "libcamera") && cam.pixel_format == "MJPG" &&
      !built.mjpg_decoding)
    return {Code::kUnsupported, "$.camera.pixel_format: MJPG decoding is not in this build "
                                "(install libjpeg-dev and configure the build again)"};
  return Status::Ok();
}

std::vector<Device*> RigDevices::AttachmentSources() {
  std::vector<Device*> sources;
  if (camera) sources.push_back(camera.get());
  if (range_scanner) sources.push_back(range_scanner.get());
  if (turntable) sources.push_back(turntable.get());
  return sources;
}

Status OpenRigDevices(const RigConfig& config, Clock& clock, RigDevices& out) {
  Context c{config, clock, out, nullptr};
  return Open(c);
}

std::vector<DeviceProbe> ProbeRigDevices(const RigConfig& config, Clock& clock, RigDevices& out) {
  Context c{config, clock, out, nullptr};
  std::vector<DeviceProbe> probes;
  for (const auto& [key, line] : config.lines) {
    Status s;
    if (line.direction == "input") {
      std::unique_ptr<DigitalInput> in;
      s = OpenInput(c, key, in);
    } else {
      std::unique_ptr<DigitalOutput> o;
      s = OpenOutput(c, key, o);
    }
    probes.push_back({"line " + key, "$.lines." + key, s});
  }
  const RigConfig& cfg = config;
  probes.push_back({"turntable", "$.turntable",
                    MakeFrom(TurntableBackends(), cfg.turntable.backend, "$.turntable", c,
                             out.turntable)});
  probes.push_back({"camera", "$.camera",
                    MakeFrom(CameraBackends(), cfg.camera.backend, "$.camera", c, out.camera)});
  probes.push_back({"range scanner", "$.range_scanner",
                    MakeFrom(ScannerBackends(), cfg.range_scanner.backend, "$.range_scanner", c,
                             out.range_scanner)});
  for (std::size_t i = 0; i < cfg.lights.size(); ++i) {
    const LightConfig& l = cfg.lights[i];
    std::unique_ptr<DigitalOutput> line;
    Status s = OpenOutput(c, l.line, line);
    if (s.ok()) out.lights[l.id] = std::make_unique<GpioLight>(std::move(line), c.clock);
    probes.push_back({"light " + std::to_string(l.id),
                      "$.lights[" + std::to_string(i) + "]", s});
  }
  if (!cfg.button.line.empty()) {
    std::unique_ptr<DigitalInput> line;
    Status s = OpenInput(c, cfg.button.line, line);
    if (s.ok()) out.button = std::make_unique<GpioButton>(cfg.button, std::move(line), c.clock);
    probes.push_back({"button", "$.button", s});
  }
  if (!cfg.status_led_line.empty())
    probes.push_back({"status LED", "$.status_led_line",
                      OpenOutput(c, cfg.status_led_line, out.status_led)});
  if (!cfg.button.led_line.empty())
    probes.push_back({"button LED", "$.button.led_line",
                      OpenOutput(c, cfg.button.led_line, out.button_led)});
  return probes;
}

Status OpenRigDevices(std::shared_ptr<sim::SimWorld> world, RigDevices& out) {
  Context c{world->config, world->clock, out, world};
  out.backends.push_back(world);
  return Open(c);
}

}  // namespace er::hal
