#pragma once
// The status LED: steady on when idle, a fast blink while scanning, a double flash on a fault.
// The pattern is a pure function of the mode and the time since the mode began, so a test can
// check it on the simulated line with a virtual clock; on the rig a small thread ticks it.
#include <condition_variable>
#include <mutex>
#include <thread>

#include "common/clock.h"
#include "firmware/sequencer.h"
#include "hal/digital_line.h"

namespace er {

enum class LedMode { kOff, kIdle, kScanning, kFault };
const char* LedModeName(LedMode m);
// What the LED shows for a sequencer state: homing..capturing scan, a fault faults, the rest
// (idle, done, aborted) is idle.
LedMode LedModeFor(ScanState s);

// The pattern's level `since` ns after the mode began, and how long until it next changes
// (a very long time for a steady level).
bool LedLevelAt(LedMode mode, Nanos since);
Nanos LedTimeToChange(LedMode mode, Nanos since);

class StatusLed {
 public:
  // Blink half-period while scanning, and the fault pattern's flash and gap lengths.
  static constexpr Nanos kScanHalfPeriodNs = 100 * kNsPerMs;   // 5 Hz
  static constexpr Nanos kFaultFlashNs = 100 * kNsPerMs;       // two flashes, then dark
  static constexpr Nanos kFaultPeriodNs = 1000 * kNsPerMs;

  // `clock` times the pattern; the line must outlive this object.
  StatusLed(hal::DigitalOutput& line, Clock& clock);
  // Stops the thread and switches the LED off.
  ~StatusLed();

  // Any thread; applies the new pattern's first level at once.
  void SetMode(LedMode mode);
  LedMode mode() const;
  // Writes the level the pattern has now; returns the clock time of its next change.
  Nanos Tick();
  // Ticks on a thread that waits in real time (never on `clock`, so a virtual device clock is
  // not moved by it), waking at each change and at least every 100 ms.
  void StartThread();
  void StopThread();

 private:
  hal::DigitalOutput& line_;
  Clock& clock_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  LedMode mode_ = LedMode::kOff;
  Nanos mode_start_ = 0;
  int level_ = -1;  // last level written; -1 before the first write
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace er
