// Firmware figures (issue 6): the sequencer's own time per stop beyond motion, settling and
// exposure; the stepper thread's lateness against its intended step times (real clock, simulated
// lines); rigd's peak memory over a 120-frame scan at 1280x960. Prints each with its target.
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>

#include <CLI/CLI.hpp>
#include <asio.hpp>

#include "common/atomic_file.h"
#include "common/clock.h"
#include "common/log.h"
#include "common/rig_config.h"
#include "firmware/sequencer.h"
#include "firmware/spool.h"
#include "hal/drivers/stepper_turntable.h"
#include "hal/rig_devices.h"
#include "hal/sim/sim_gpio.h"
#include "hal/sim/sim_table.h"

extern char** environ;

namespace er {
namespace {

using Wall = std::chrono::steady_clock;
double Since(Wall::time_point t0) {
  return std::chrono::duration<double, std::milli>(Wall::now() - t0).count();
}

// Devices that account for the wall time spent inside them, so what is left of a stop's wall
// time is the sequencer's own: state changes, tags, checksums, the spool write, the observers.
// On a VirtualClock the motion, settling and exposure cost no wall time (every millisecond of
// the sequencer's work counts, as if the table moved in zero time); on a RealClock they take
// the rig's real time, so work the sequencer overlaps with them (the spool writer thread) is
// free, as it is on a rig, and only what delays the next stop counts.
struct DeviceTime {
  double ms = 0;
};
class Timed {
 public:
  explicit Timed(DeviceTime& t) : t_(t), t0_(Wall::now()) {}
  ~Timed() { t_.ms += Since(t0_); }

 private:
  DeviceTime& t_;
  Wall::time_point t0_;
};

class StubTable final : public hal::Turntable {
 public:
  StubTable(Clock& c, DeviceTime& t) : clock_(c), t_(t) {}
  std::string Name() const override { return "stub-table"; }
  Status Enable(bool) override { return Status::Ok(); }
  Status Home() override { return {Code::kUnsupported, "stub"}; }
  Status MoveTo(double a) override {
    Timed timed(t_);
    angle_ = a;
    clock_.SleepFor(200 * kNsPerMs);  // motion
    return Status::Ok();
  }
  Status WaitSettled(Nanos& settled) override {
    Timed timed(t_);
    clock_.SleepFor(150 * kNsPerMs);
    settled = clock_.Now();
    return Status::Ok();
  }
  double MeasuredAngle() const override { return angle_; }
  void Halt() override {}

 private:
  Clock& clock_;
  DeviceTime& t_;
  double angle_ = 0;
};

class StubCamera final : public hal::Camera {
 public:
  StubCamera(Clock& c, DeviceTime& t, int w, int h) : clock_(c), t_(t) {
    frame_.width = w;
    frame_.height = h;
    frame_.pixel_format = "RGB24";
    frame_.data.resize(static_cast<std::size_t>(w) * h * 3);
    std::uint32_t x = 1;
    for (auto& b : frame_.data) b = static_cast<std::uint8_t>((x = x * 1103515245u + 12345u) >> 24);
  }
  std::string Name() const override { return "stub-camera"; }
  Status Configure(const hal::CameraSettings&) override { return Status::Ok(); }
  Status Start() override { return Status::Ok(); }
  Status Stop() override { return Status::Ok(); }
  Status Capture(hal::CameraFrame& out, Nanos) override {
    Timed timed(t_);
    out = frame_;  // a real backend hands over its buffer: the copy counts as the device's
    out.exposure_start_ns = clock_.Now();
    clock_.SleepFor(8 * kNsPerMs);  // exposure
    return Status::Ok();
  }

 private:
  Clock& clock_;
  DeviceTime& t_;
  hal::CameraFrame frame_;
};

// `real_motion`: the devices' 200 ms move, 150 ms settle and 8 ms exposure take real time.
void BenchSequencer(const RigConfig& base, int width, int height, int stops,
                    const std::string& spool_dir, bool real_motion) {
  RigConfig config = base;
  config.camera.width = width;
  config.camera.height = height;
  config.profiles["bench"].passes = {PassConfig{"colour", stops, 3.0, 0.0, {}}};
  VirtualClock virtual_clock;
  RealClock real_clock;
  Clock& clock = real_motion ? static_cast<Clock&>(real_clock) : virtual_clock;
  DeviceTime device;
  hal::RigDevices devices;
  devices.turntable = std::make_unique<StubTable>(clock, device);
  devices.camera = std::make_unique<StubCamera>(clock, device, width, height);
  std::filesystem::remove_all(spool_dir);
  SpoolOptions so;
  so.dir = spool_dir;
  so.min_free_bytes = 0;
  std::unique_ptr<Spool> spool;
  Status s = Spool::Open(so, spool);
  if (!s.ok()) {
    std::cerr << "spool: " << s.ToString() << "\n";
    return;
  }
  std::atomic<bool> abort{false};
  Sequencer seq(config, devices, clock, *spool, {}, abort);
  const auto t0 = Wall::now();
  const ScanResult r = seq.Run("bench");
  const double total = Since(t0);
  const double own = (total - device.ms) / stops;
  if (real_motion) {
    std::printf("sequencer overhead %dx%d RGB, %d stops, real-time motion (358 ms a stop; spool "
                "on %s, fsync'd): %.2f ms per stop beyond motion, settling and exposure (target "
                "<= 2 ms) %s; state %s, %d frames\n",
                width, height, stops, spool_dir.c_str(), own, own <= 2.0 ? "MET" : "MISSED",
                ScanStateName(r.state), r.frames.colour);
  } else {
    std::printf("sequencer work %dx%d RGB, %d stops, zero-time motion (spool on %s, fsync'd): "
                "%.2f ms per stop of wall time with nothing to overlap (throughput bound, not "
                "the target figure); state %s, %d frames\n",
                width, height, stops, spool_dir.c_str(), own, ScanStateName(r.state),
                r.frames.colour);
  }
  std::filesystem::remove_all(spool_dir);
}

void BenchStepper(const RigConfig& base, int moves, double deg) {
  RigConfig config = base;
  RealClock clock;
  hal::sim::SimGpioChip chip("sim0", clock);
  hal::sim::SimTable table(config, chip);
  auto out = [&](const std::string& key) {
    const LineConfig& l = config.lines.at(key);
    return chip.OpenOutput(l.offset, key, l.active_low);
  };
  hal::StepperTurntable tt(config.turntable, out(config.turntable.step_line),
                           out(config.turntable.dir_line), out(config.turntable.enable_line),
                           nullptr, clock);
  std::vector<Nanos> late;
  tt.TraceStepTiming(&late);
  (void)tt.Enable(true);
  for (int i = 0; i < moves; ++i) {
    Status s = tt.MoveTo((i % 2 == 0) ? deg : 0.0);
    if (!s.ok()) std::cerr << "move: " << s.ToString() << "\n";
  }
  tt.TraceStepTiming(nullptr);
  if (late.empty()) return;
  std::sort(late.begin(), late.end());
  auto pct = [&](double p) {
    return late[std::min(late.size() - 1, static_cast<std::size_t>(p * late.size()))] / 1e3;
  };
  std::printf("stepper timing, real clock, %zu steps (%d moves of %.0f deg, %.0f deg/s): late by "
              "median %.1f us, p99 %.1f us, max %.1f us against the intended step times\n",
              late.size(), moves, deg, config.turntable.max_speed_dps, pct(0.5), pct(0.99),
              late.back() / 1e3);
}

// Runs rigd on the virtual clock with a 1280x960 sim config and `colour` colour frames (plus the
// profile's range pass); returns its peak RSS in MB (wait4's ru_maxrss) or -1.
double RigdPeakMb(const std::string& rigd, nlohmann::json j, const std::string& dir, int colour,
                  int range) {
  j["camera"]["width"] = 1280;
  j["camera"]["height"] = 960;
  j["calibration"]["camera"]["intrinsics"] = {
      {"width", 1280}, {"height", 960}, {"fx", 1800.0}, {"fy", 1800.0}, {"cx", 640.0}, {"cy", 480.0}};
  j["sim"]["supersample"] = 1;
  j["uplink"]["spool_dir"] = dir + "/spool";
  j["profiles"]["bench"] = {
      {"passes",
       {{{"pass", "range"}, {"count", range}, {"step_deg", 30.0}},
        {{"pass", "colour"}, {"count", colour}, {"step_deg", 3.0}, {"lights", {0}}}}}};
  const std::string cfg = dir + "/rig.json";
  if (!WriteFileAtomic(cfg, j.dump()).ok()) return -1;
  // A port nobody listens on: the frames stay in the spool, as with an absent host.
  asio::io_context io;
  asio::ip::tcp::acceptor probe(io, asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  const int port = probe.local_endpoint().port();
  probe.close();
  std::vector<std::string> args = {rigd, "--config", cfg, "--scan", "bench", "--clock", "virtual",
                                   "--drain-timeout", "0", "--port", std::to_string(port),
                                   "--log-level", "warn"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, rigd.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  rusage ru{};
  if (wait4(pid, &status, 0, &ru) != pid) return -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::cerr << "rigd exited with " << status << "\n";
    return -1;
  }
  std::filesystem::remove_all(dir + "/spool");
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

}  // namespace
}  // namespace er

int main(int argc, char** argv) {
  std::string config_path = std::string(ER_SOURCE_DIR) + "/rig-config/sim.json";
  std::string rigd = (std::filesystem::path(argv[0]).parent_path() / "rigd").string();
  std::string spool = "/var/tmp/er-bench-spool";
  int stops = 120, rt_stops = 40, moves = 6, frames = 120;
  double move_deg = 180;
  bool skip_rigd = false;
  CLI::App app{"bench_firmware: sequencer overhead, stepper timing, rigd peak memory"};
  app.add_option("--config", config_path)->capture_default_str();
  app.add_option("--rigd", rigd)->capture_default_str();
  app.add_option("--spool", spool, "scratch spool folder (on the disk the rig would use)")
      ->capture_default_str();
  app.add_option("--stops", stops, "stops of the zero-time-motion runs")->capture_default_str();
  app.add_option("--rt-stops", rt_stops, "stops of the real-time-motion runs (358 ms each; the last write is not overlapped)")
      ->capture_default_str();
  app.add_option("--moves", moves)->capture_default_str();
  app.add_option("--move-deg", move_deg)->capture_default_str();
  app.add_option("--frames", frames, "colour frames of the rigd memory scan")->capture_default_str();
  app.add_flag("--skip-rigd", skip_rigd);
  CLI11_PARSE(app, argc, argv);
  er::SetLogLevels("warn");
  er::RigConfig config;
  er::Status s = er::LoadRigConfig(config_path, config);
  if (!s.ok()) {
    std::cerr << s.ToString() << "\n";
    return 2;
  }
  er::BenchSequencer(config, 640, 480, rt_stops, spool, /*real_motion=*/true);
  er::BenchSequencer(config, 1280, 960, rt_stops, spool, /*real_motion=*/true);
  er::BenchSequencer(config, 640, 480, stops, spool, /*real_motion=*/false);
  er::BenchSequencer(config, 1280, 960, stops, spool, /*real_motion=*/false);
  er::BenchStepper(config, moves, move_deg);
  if (!skip_rigd) {
    nlohmann::json j;
    std::ifstream(config_path) >> j;
    const std::string dir = spool + "-rigd";
    std::filesystem::create_directories(dir);
    const double base = er::RigdPeakMb(rigd, j, dir, 1, 1);
    const double full = er::RigdPeakMb(rigd, j, dir, frames, 12);
    std::printf("rigd peak RSS (VmHWM), 1280x960 sim rig, virtual clock: %.1f MB for 1 range + 1 "
                "colour frame, %.1f MB for 12 range + %d colour frames (target <= 64 MB) %s\n",
                base, full, frames, full > 0 && full <= 64 ? "MET" : "MISSED");
    std::filesystem::remove_all(dir);
  }
  return 0;
}
