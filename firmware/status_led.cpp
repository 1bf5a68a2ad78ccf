#include "firmware/status_led.h"

#include <algorithm>
#include <chrono>

#include "common/log.h"

namespace er {
namespace {

constexpr Nanos kSteady = 3600 * kNsPerSec;  // "never changes" for a steady level

}  // namespace

const char* LedModeName(LedMode m) {
  switch (m) {
    case LedMode::kOff: return "off";
    case LedMode::kIdle: return "idle";
    case LedMode::kScanning: return "scanning";
    case LedMode::kFault: return "fault";
  }
  return "?";
}

LedMode LedModeFor(ScanState s) {
  switch (s) {
    case ScanState::kHoming:
    case ScanState::kMoving:
    case ScanState::kSettling:
    case ScanState::kCapturing: return LedMode::kScanning;
    case ScanState::kFault: return LedMode::kFault;
    default: return LedMode::kIdle;
  }
}

bool LedLevelAt(LedMode mode, Nanos since) {
  since = std::max<Nanos>(since, 0);
  switch (mode) {
    case LedMode::kOff: return false;
    case LedMode::kIdle: return true;
    case LedMode::kScanning: return (since / StatusLed::kScanHalfPeriodNs) % 2 == 0;
    case LedMode::kFault: {
      // on, off, on, then dark for the rest of the period
      const Nanos phase = since % StatusLed::kFaultPeriodNs;
      return phase < 3 * StatusLed::kFaultFlashNs && (phase / StatusLed::kFaultFlashNs) % 2 == 0;
    }
  }
  return false;
}

Nanos LedTimeToChange(LedMode mode, Nanos since) {
  since = std::max<Nanos>(since, 0);
  switch (mode) {
    case LedMode::kOff:
    case LedMode::kIdle: return kSteady;
    case LedMode::kScanning:
      return StatusLed::kScanHalfPeriodNs - since % StatusLed::kScanHalfPeriodNs;
    case LedMode::kFault: {
      const Nanos phase = since % StatusLed::kFaultPeriodNs;
      if (phase < 3 * StatusLed::kFaultFlashNs)
        return StatusLed::kFaultFlashNs - phase % StatusLed::kFaultFlashNs;
      return StatusLed::kFaultPeriodNs - phase;
    }
  }
  return kSteady;
}

StatusLed::StatusLed(hal::DigitalOutput& line, Clock& clock) : line_(line), clock_(clock) {
  mode_start_ = clock_.Now();
}

StatusLed::~StatusLed() {
  StopThread();
  (void)line_.Set(false);
}

void StatusLed::SetMode(LedMode mode) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (mode == mode_) return;
    mode_ = mode;
    mode_start_ = clock_.Now();
  }
  Log("led")->debug("status LED: {}", LedModeName(mode));
  Tick();
  cv_.notify_all();
}

LedMode StatusLed::mode() const {
  std::lock_guard<std::mutex> lock(mu_);
  return mode_;
}

Nanos StatusLed::Tick() {
  std::lock_guard<std::mutex> lock(mu_);
  const Nanos now = clock_.Now();
  const bool level = LedLevelAt(mode_, now - mode_start_);
  if (level_ != static_cast<int>(level)) {
    Status s = line_.Set(level);
    if (s.ok()) level_ = level;
    else Log("led")->warn("status LED: {}", s.ToString());
  }
  return now + LedTimeToChange(mode_, now - mode_start_);
}

void StatusLed::StartThread() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stop_) {
      lock.unlock();
      const Nanos next = Tick();
      lock.lock();
      const Nanos wait = std::clamp<Nanos>(next - clock_.Now(), kNsPerMs, 100 * kNsPerMs);
      cv_.wait_for(lock, std::chrono::nanoseconds(wait));
    }
  });
}

void StatusLed::StopThread() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

}  // namespace er
