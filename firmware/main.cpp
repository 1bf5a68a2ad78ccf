// rigd: the EigenRig firmware (protocol.md). Loads the rig-config, opens the devices, streams
// the spool to the host, and runs scan profiles on --scan or on button presses until a signal.
#include <malloc.h>
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "common/clock.h"
#include "common/log.h"
#include "common/rig_config.h"
#include "firmware/preflight.h"
#include "firmware/sd_notifier.h"
#include "firmware/sequencer.h"
#include "firmware/spool.h"
#include "firmware/status_led.h"
#include "firmware/uplink.h"
#include "hal/rig_devices.h"

namespace {

constexpr int kExitFault = 1;
constexpr int kExitBadConfig = 2;

struct Args {
  std::string config = "rig-config/sim.json";
  std::string scan;
  bool check_config = false;
  bool preflight = false;
  std::string host;
  int port = 0;
  std::string spool;
  std::string clock = "real";
  double drain_timeout_s = 30;
  std::string log_level;
};

// Receives SIGINT/SIGTERM in one thread (they are blocked everywhere else), so a signal never
// interrupts the capture path: it only sets the flags the loops check.
class SignalWatcher {
 public:
  explicit SignalWatcher(const sigset_t& set) : set_(set) {
    thread_ = std::thread([this] {
      for (;;) {
        int sig = 0;
        if (sigwait(&set_, &sig) != 0) continue;
        if (quitting_) return;
        er::Log("rigd")->warn("signal {}: stopping", strsignal(sig));
        std::lock_guard<std::mutex> lock(mu);
        stop = true;
        cv.notify_all();
      }
    });
  }
  ~SignalWatcher() {
    quitting_ = true;
    pthread_kill(thread_.native_handle(), SIGTERM);
    thread_.join();
  }

  std::mutex mu;
  std::condition_variable cv;
  std::atomic<bool> stop{false};

 private:
  sigset_t set_;
  std::atomic<bool> quitting_{false};
  std::thread thread_;
};

// The heap in use now (glibc's count, without the allocator's own overhead). Sampled by the event
// loop for the peak rigd logs at exit: under qemu-user the process's RSS also counts the
// emulator, the heap only rigd.
std::size_t HeapInUse() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

int Run(const Args& args, const sigset_t& signals) {
  auto log = er::Log("rigd");
  er::RigConfig config;
  er::Status s = er::LoadRigConfig(args.config, config);
  if (!s.ok()) {
    std::cerr << "rigd: " << s.message() << "\n";
    return kExitBadConfig;
  }
  s = er::hal::CheckBackendsBuilt(config);
  if (!s.ok()) {
    std::cerr << "rigd: " << args.config << ": " << s.message() << "\n";
    return kExitBadConfig;
  }
  if (args.clock == "virtual") {
    const std::vector<std::string> real = er::hal::RealDevices(config);
    if (!real.empty()) {
      std::string list;
      for (const std::string& d : real) list += (list.empty() ? "" : ", ") + d;
      std::cerr << "rigd: --clock virtual runs only a wholly simulated rig (time jumps forward, "
                   "so step pulses would go out back to back); "
                << args.config << " has real devices: " << list << "\n";
      return kExitBadConfig;
    }
  }
  if (!args.host.empty()) config.uplink.host = args.host;
  if (args.port != 0) config.uplink.port = args.port;
  if (!args.spool.empty()) config.uplink.spool_dir = args.spool;
  const er::UplinkOptions uplink_options = er::UplinkOptions::FromConfig(config.uplink);
  s = uplink_options.Check();
  if (!s.ok()) {
    std::cerr << "rigd: " << args.config << ": " << s.message() << "\n";
    return kExitBadConfig;
  }
  if (!args.scan.empty() && !config.profiles.count(args.scan)) {
    std::string have;
    for (const auto& [name, p] : config.profiles) have += (have.empty() ? "" : ", ") + name;
    std::cerr << "rigd: --scan: " << args.config << " has no profile '" << args.scan
              << "' (profiles: " << have << ")\n";
    return kExitBadConfig;
  }
  if (args.preflight) {
    er::PreflightOptions options;
    if (!args.scan.empty()) options.profile = args.scan;
    er::RealClock clock;
    return er::PrintPreflight(er::RunPreflight(config, options, clock), std::cout);
  }
  if (args.check_config) {
    std::cout << "rigd: " << args.config << ": config ok (rig '" << config.name << "', "
              << config.profiles.size() << " profiles)\n";
    return 0;
  }

  SignalWatcher signal_watcher(signals);
  er::RealClock real_clock;
  er::VirtualClock virtual_clock;
  er::Clock& device_clock =
      args.clock == "virtual" ? static_cast<er::Clock&>(virtual_clock) : real_clock;

  er::SpoolOptions spool_options;
  spool_options.dir = config.uplink.spool_dir;
  std::unique_ptr<er::Spool> spool;
  s = er::Spool::Open(spool_options, spool);
  if (!s.ok()) {
    std::cerr << "rigd: " << s.message() << "\n";
    return kExitFault;
  }
  // The uplink runs on real time whatever the devices' clock: the host is a real peer.
  er::Uplink uplink(*spool, uplink_options);
  s = uplink.Start();
  if (!s.ok()) {
    std::cerr << "rigd: " << s.message() << "\n";
    return kExitFault;
  }

  er::hal::RigDevices devices;
  s = er::hal::OpenRigDevices(config, device_clock, devices);
  if (!s.ok()) {
    std::cerr << "rigd: " << s.message() << "\n";
    return kExitFault;
  }
  log->info("rig '{}' ready; uplink to {}:{}, spool {}, {} clock", config.name,
            config.uplink.host, config.uplink.port, config.uplink.spool_dir, args.clock);
  // The LED blinks in real time whatever the devices' clock (a person watches it).
  std::unique_ptr<er::StatusLed> led;
  if (devices.status_led) {
    led = std::make_unique<er::StatusLed>(*devices.status_led, real_clock);
    led->SetMode(er::LedMode::kIdle);
    led->StartThread();
  }
  er::SdNotifier notifier;
  notifier.Ready(args.scan.empty() ? "idle" : "scanning '" + args.scan + "'");

  std::atomic<bool> abort{false};
  std::atomic<bool> scanning{false};
  std::atomic<bool> person_wait{false};  // the sequencer reads the button itself meanwhile
  std::optional<er::ScanResult> last;
  std::thread worker;
  auto start_scan = [&](const std::string& profile) {
    if (worker.joinable()) worker.join();
    abort = false;
    scanning = true;
    worker = std::thread([&, profile] {
      er::Sequencer seq(config, devices, device_clock, *spool, [&] { uplink.Notify(); }, abort,
                        er::SequencerOptions::FromConfig(config));
      seq.SetStateObserver([&, profile](er::ScanState st) {
        person_wait = st == er::ScanState::kWaiting;
        if (led) led->SetMode(er::LedModeFor(st));
        if (er::LedModeFor(st) != er::LedMode::kScanning || st == er::ScanState::kHoming)
          notifier.Status(std::string(er::ScanStateName(st)) + " (profile '" + profile + "')");
      });
      er::ScanResult r = seq.Run(profile);
      std::lock_guard<std::mutex> lock(signal_watcher.mu);
      last = r;
      scanning = false;
      signal_watcher.cv.notify_all();
    });
  };
  // The flag stops the sequencer between steps; Halt stops a move in progress at once (the
  // turntable latches it until the next Enable(true), which the next scan does).
  auto request_abort = [&] {
    abort = true;
    if (devices.turntable) devices.turntable->Halt();
  };
  const std::string button_profile =
      config.profiles.count("default") || config.profiles.empty() ? "default"
                                                                  : config.profiles.begin()->first;

  if (!args.scan.empty()) {
    start_scan(args.scan);
  } else if (!devices.button) {
    log->warn("the rig has no button: nothing to do until a signal (use --scan PROFILE)");
  } else {
    log->info("waiting for the button: short press scans '{}', long press aborts",
              button_profile);
  }

  // The event loop: button presses, signals, the end of a --scan run.
  std::size_t peak_heap = HeapInUse();
  for (;;) {
    notifier.KeepAlive();
    peak_heap = std::max(peak_heap, HeapInUse());
    if (signal_watcher.stop) {
      notifier.Stopping();
      if (scanning) request_abort();
      break;
    }
    if (!args.scan.empty() && !scanning) break;
    if (!devices.button) {
      std::unique_lock<std::mutex> lock(signal_watcher.mu);
      signal_watcher.cv.wait_for(lock, std::chrono::milliseconds(200));
      continue;
    }
    if (scanning && person_wait) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    // On a virtual clock a wait would advance the devices' time under a running scan, so the
    // button is polled there instead.
    const bool poll = device_clock.IsVirtual();
    er::hal::Press press;
    s = devices.button->WaitPress(poll ? 0 : er::Ms(200), press);
    if (s.ok() && press == er::hal::Press::kLong) {
      if (scanning) {
        log->warn("long press: aborting the scan");
        request_abort();
      }
    } else if (s.ok()) {
      if (scanning || !args.scan.empty())
        log->info("short press ignored: a scan is running");
      else
        start_scan(button_profile);
    } else if (s.code() == er::Code::kTimeout) {
      if (poll) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    } else {
      log->error("button: {}", s.ToString());
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  if (worker.joinable()) worker.join();

  int rc = 0;
  if (!args.scan.empty() && last) {
    rc = last->ExitCode();
    if (!signal_watcher.stop) {
      // Never fails for an absent host: whatever is not acknowledged stays for the next start.
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::milliseconds(static_cast<long long>(args.drain_timeout_s * 1000));
      while (!signal_watcher.stop && std::chrono::steady_clock::now() < deadline &&
             !uplink.WaitDrained(100)) {
        notifier.KeepAlive();
      }
    }
    std::cout << "rigd: " << last->Summary() << "; spool pending " << spool->PendingCount()
              << std::endl;
  } else if (last && last->state == er::ScanState::kFault) {
    rc = kExitFault;
  }
  uplink.Stop();
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0)
    log->info("peak RSS {:.1f} MB, peak heap {:.1f} MB (sampled)",
              static_cast<double>(usage.ru_maxrss) / 1024.0,
              static_cast<double>(std::max(peak_heap, HeapInUse())) / (1024.0 * 1024.0));
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  // Block the stop signals before any thread exists, so every thread inherits the mask and only
  // the signal watcher receives them. A host that vanishes must not kill us with SIGPIPE.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  Args args;
  CLI::App app{
      "rigd: the EigenRig turntable capture firmware. Loads a rig-config, streams the spool to "
      "the host (`etex receive`), and runs scan profiles: at once with --scan, or on a short "
      "press of the rig's button (a long press aborts). SIGINT/SIGTERM abort a running scan and "
      "stop."};
  app.add_option("--config", args.config, "rig-config JSON file")->capture_default_str();
  app.add_option("--scan", args.scan,
                 "run this profile at once, wait up to --drain-timeout for the host to "
                 "acknowledge everything, then exit");
  app.add_flag("--check-config", args.check_config,
               "validate the config (and --scan's profile) and exit: 0 ok, 2 bad");
  app.add_flag("--preflight", args.preflight,
               "open every configured device, check the camera's format and size and the "
               "spool's room for the scan (--scan's profile, else default); one line per check; "
               "exit 0 all ok, 1 a check failed, 2 bad config");
  app.add_option("--host", args.host,
                 "host to stream to (overrides uplink.host; the port goes in --port)");
  app.add_option("--port", args.port, "TCP port of the host (overrides uplink.port)")
      ->check(CLI::Range(1, 65535));
  app.add_option("--spool", args.spool, "spool folder (overrides uplink.spool_dir)");
  app.add_option("--clock", args.clock,
                 "devices' clock: real, or virtual (a scan takes only the render time; the "
                 "uplink always uses real time)")
      ->check(CLI::IsMember({"real", "virtual"}))
      ->capture_default_str();
  app.add_option("--drain-timeout", args.drain_timeout_s,
                 "seconds to wait after --scan for the spool to drain (undelivered messages "
                 "stay in the spool for the next start)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--log-level", args.log_level,
                 "trace|debug|info|warn|error|critical|off, or per category: "
                 "\"info,uplink=debug,seq=debug\" (default: $ER_LOG, else info)");
  app.footer(
      "Exit codes: 0 done, 1 runtime fault, 2 bad config or bad argument, 3 aborted.\n"
      "With --scan the exit code is the scan's; an absent host is not an error.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadConfig;
  }
  if (app.count("--log-level") && !er::SetLogLevels(args.log_level)) {
    std::cerr << "rigd: --log-level: bad level '" << args.log_level << "'\n";
    return kExitBadConfig;
  }
  return Run(args, signals);
}
