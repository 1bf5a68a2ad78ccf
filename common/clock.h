#pragma once
// Time in the capture path is CLOCK_MONOTONIC nanoseconds. Devices and the sequencer take a Clock
// so that tests run whole scans on a VirtualClock: fast and deterministic.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace er {

using Nanos = std::int64_t;
constexpr Nanos kNsPerMs = 1'000'000;
constexpr Nanos kNsPerSec = 1'000'000'000;
inline constexpr Nanos Ms(double ms) { return static_cast<Nanos>(ms * 1e6); }
inline constexpr double ToMs(Nanos ns) { return static_cast<double>(ns) / 1e6; }

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Nanos Now() const = 0;
  // Sleeps until the absolute time t (no drift over a sequence of sleeps).
  virtual void SleepUntil(Nanos t) = 0;
  void SleepFor(Nanos d) { SleepUntil(Now() + d); }
  virtual bool IsVirtual() const { return false; }
};

// CLOCK_MONOTONIC with absolute clock_nanosleep.
class RealClock final : public Clock {
 public:
  Nanos Now() const override;
  void SleepUntil(Nanos t) override;
};

// Time that only moves when someone sleeps or advances it: sleeping jumps straight to the
// wake-up time. Several threads may sleep on it; time never goes backwards.
class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(Nanos start = 1'000 * kNsPerSec) : now_(start) {}
  Nanos Now() const override { return now_.load(); }
  void SleepUntil(Nanos t) override;
  void Advance(Nanos d) { SleepUntil(Now() + d); }
  bool IsVirtual() const override { return true; }

 private:
  std::atomic<Nanos> now_;
  std::mutex mu_;
};

// The process-wide real clock.
Clock& SystemClock();

}  // namespace er
