#include "common/clock.h"

#include <cerrno>
#include <ctime>

namespace er {

Nanos RealClock::Now() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanos>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

void RealClock::SleepUntil(Nanos t) {
  timespec ts{};
  ts.tv_sec = t / kNsPerSec;
  ts.tv_nsec = t % kNsPerSec;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void VirtualClock::SleepUntil(Nanos t) {
  std::lock_guard<std::mutex> lock(mu_);
  if (t > now_.load()) now_.store(t);
}

Clock& SystemClock() {
  static RealClock clock;
  return clock;
}

}  // namespace er
