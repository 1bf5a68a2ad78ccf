#pragma once
// The kernel-test guest's index-sensor emulator: an emulated turntable that follows the STEP and
// DIR values the kernel logs for gpio-sim lines (the gpio_value tracepoint, read live from
// trace_pipe of a tracing instance of its own) and drives the index input through
// sim_gpioN/pull whenever the table enters or leaves its index window. It can "lose" STEP edges
// (the table slipped). Used by gpio_stepper_index_test.cpp; it needs nothing of the project, so
// a small main can run it as a background process beside rigd.
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>

namespace er::guest {

namespace fs = std::filesystem;

// The guest's /init creates one gpio-sim bank; its chip directory, or empty outside the guest.
inline fs::path SimChip() {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/sys/devices/platform/gpio-sim.0", ec))
    if (e.path().filename().string().rfind("gpiochip", 0) == 0) return e.path();
  return {};
}

// The global GPIO number base of that chip (the trace names lines by global number).
inline int SimChipBase() {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/sys/class/gpio", ec)) {
    std::ifstream label(e.path() / "label"), base(e.path() / "base");
    std::string l;
    int b = -1;
    if (label >> l && base >> b && l == "rig-bank0") return b;
  }
  return -1;
}

// The emulated table: whole motor steps, `rev` per revolution; the index sensor is asserted
// (line high) while the table is within `half_width` steps of 0 (mod rev).
// One value set on a GPIO line, from a line of the kernel's gpio_value tracepoint:
// "  guest_tests-83  [001] .....  41.502811: gpio_value: 512 set 1" (time in s of the trace clock).
struct GpioSet {
  int gpio = -1;
  int value = 0;
  double seconds = 0;
};
inline bool ParseGpioSet(const std::string& line, GpioSet& out) {
  const auto at = line.find(": gpio_value: ");
  if (at == std::string::npos) return false;
  unsigned gpio = 0;
  char op[8] = {};
  int value = 0;
  if (std::sscanf(line.c_str() + at + 14, "%u %7s %d", &gpio, op, &value) != 3) return false;
  if (std::strcmp(op, "set") != 0) return false;
  const auto space = line.rfind(' ', at - 1);
  out = {static_cast<int>(gpio), value, std::atof(line.substr(space + 1, at - space - 1).c_str())};
  return true;
}

class SensorEmulator {
 public:
  static constexpr const char* kInstance = "/sys/kernel/tracing/instances/er-index-emu";

  SensorEmulator(fs::path chip_dir, int step_gpio, int dir_gpio, int index_offset, long long rev,
                 long long half_width, long long start)
      : pull_(chip_dir / ("sim_gpio" + std::to_string(index_offset)) / "pull"),
        step_gpio_(step_gpio), dir_gpio_(dir_gpio), rev_(rev), half_(half_width), pos_(start) {
    asserted_ = InWindow(pos_);
    WritePull(asserted_);
    ::rmdir(kInstance);
    ok_ = ::mkdir(kInstance, 0755) == 0 && Write("trace_clock", "mono") &&
          Write("events/gpio/gpio_value/enable", "1") && Write("tracing_on", "1");
    if (ok_) fd_ = ::open((fs::path(kInstance) / "trace_pipe").c_str(), O_RDONLY | O_NONBLOCK);
    ok_ = ok_ && fd_ >= 0;
    if (ok_) thread_ = std::thread([this] { Loop(); });
  }
  ~SensorEmulator() {
    run_ = false;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
    Write("tracing_on", "0");
    Write("events/gpio/gpio_value/enable", "0");
    ::rmdir(kInstance);
  }
  bool ok() const { return ok_; }

  // The next n STEP rising edges do not move the table (it slipped).
  void Lose(long long n) {
    std::lock_guard<std::mutex> lock(mu_);
    lose_ += n;
  }
  // Waits until every STEP/DIR value the kernel logged before this call has been applied: a
  // marker written into the same trace comes out of trace_pipe after them.
  bool Sync(std::int64_t timeout_ns) {
    const long long n = ++sync_sent_;
    if (!Write("trace_marker", "er-sync " + std::to_string(n))) return false;
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, std::chrono::nanoseconds(timeout_ns), [&] { return synced_ >= n; });
  }
  long long Position() const { std::lock_guard<std::mutex> l(mu_); return pos_; }
  long long Steps() const { std::lock_guard<std::mutex> l(mu_); return steps_; }
  long long Lost() const { std::lock_guard<std::mutex> l(mu_); return lost_; }
  int IndexChanges() const { std::lock_guard<std::mutex> l(mu_); return index_changes_; }
  // Worst time (ms) from a STEP edge that moved the table across a window edge to the pull
  // written for it (both CLOCK_MONOTONIC).
  double WorstIndexLatencyMs() const { std::lock_guard<std::mutex> l(mu_); return worst_ms_; }

 private:
  bool InWindow(long long p) const {
    const long long w = ((p % rev_) + rev_) % rev_;
    return w <= half_ || w >= rev_ - half_;
  }
  void WritePull(bool high) {
    std::ofstream f(pull_);
    f << (high ? "pull-up" : "pull-down");
  }
  static bool Write(const std::string& file, const std::string& text) {
    std::ofstream f(fs::path(kInstance) / file);
    f << text;
    f.flush();
    return static_cast<bool>(f);
  }
  void Loop() {
    // Above the step thread (SCHED_FIFO 50): the sensor must not lag the motor it watches.
    sched_param param{};
    param.sched_priority = 60;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    std::string pending;
    char buf[8192];
    while (run_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) continue;
      pending.append(buf, static_cast<std::size_t>(n));
      std::size_t start = 0;
      for (std::size_t nl; (nl = pending.find('\n', start)) != std::string::npos; start = nl + 1)
        Line(pending.substr(start, nl - start));
      pending.erase(0, start);
    }
  }
  // "  guest_tests-83  [001] .....  41.502811: gpio_value: 512 set 1"
  // "  guest_tests-83  [000] .....  41.6: tracing_mark_write: er-sync 3"
  void Line(const std::string& line) {
    if (const auto m = line.find("tracing_mark_write: er-sync "); m != std::string::npos) {
      const long long n = std::atoll(line.c_str() + m + 28);
      {
        std::lock_guard<std::mutex> lock(mu_);
        synced_ = std::max(synced_, n);
      }
      cv_.notify_all();
      return;
    }
    GpioSet set;
    if (!ParseGpioSet(line, set)) return;
    if (set.gpio == dir_gpio_) {
      dir_ = set.value ? +1 : -1;
      return;
    }
    if (set.gpio != step_gpio_) return;
    const bool rising = set.value == 1 && step_level_ == 0;
    step_level_ = set.value;
    if (!rising) return;
    bool changed = false;
    bool level = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++steps_;
      if (lose_ > 0) {
        --lose_;
        ++lost_;
        return;
      }
      pos_ += dir_;
      level = InWindow(pos_);
      changed = level != asserted_;
      asserted_ = level;
      if (changed) ++index_changes_;
    }
    if (!changed) return;
    WritePull(level);
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    const double ms = (static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9 - set.seconds) * 1e3;
    std::lock_guard<std::mutex> lock(mu_);
    worst_ms_ = std::max(worst_ms_, ms);
  }

  fs::path pull_;
  int step_gpio_, dir_gpio_;
  long long rev_, half_;
  int fd_ = -1;
  bool ok_ = false;
  std::atomic<bool> run_{true};
  std::atomic<long long> sync_sent_{0};
  std::thread thread_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  long long pos_ = 0, steps_ = 0, lose_ = 0, lost_ = 0, synced_ = 0;
  int dir_ = -1, step_level_ = 0, index_changes_ = 0;
  bool asserted_ = false;
  double worst_ms_ = 0;
};

}  // namespace er::guest
