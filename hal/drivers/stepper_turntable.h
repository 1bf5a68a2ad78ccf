#pragma once
// A stepper table on three digital lines (STEP, DIR, ENABLE) and an optional index sensor. Each
// move is precomputed as a trapezoidal profile of absolute step times and played by sleeping
// until each one (absolute clock_nanosleep on a RealClock, on its own thread with real-time
// priority when allowed). On a VirtualClock the profile plays inline: threads sleeping on a
// virtual clock would not be deterministic. Works on any DigitalOutput: gpiod or simulated.
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/digital_line.h"
#include "hal/turntable.h"

namespace er::hal {

class StepperTurntable final : public Turntable {
 public:
  // Table speed while homing (degrees/second), capped by config.max_speed_dps.
  static constexpr double kHomingSpeedDps = 15.0;
  // The index must show up within this much travel, or homing fails.
  static constexpr double kHomingSearchDeg = 370.0;

  // `index` may be null (the table then has no home). The config is trusted (validated at load).
  StepperTurntable(const TurntableConfig& config, std::unique_ptr<DigitalOutput> step,
                   std::unique_ptr<DigitalOutput> dir, std::unique_ptr<DigitalOutput> enable,
                   std::unique_ptr<DigitalInput> index, Clock& clock);

  std::string Name() const override { return "stepper-turntable"; }
  // Drives ENABLE; Enable(true) also clears a Halt().
  Status Enable(bool on) override;
  // Crawls forward onto the index, through it, and calls the middle of the index window 0.
  Status Home() override;
  // Fails with kInvalidArgument when the motor is disabled, kAborted after Halt().
  Status MoveTo(double angle_deg) override;
  // Sleeps until the last step + settle_ms.
  Status WaitSettled(Nanos& settled_ns) override;
  double MeasuredAngle() const override;
  // Stops pulsing before the next step; latched until Enable(true).
  void Halt() override;

  double MicrostepsPerDegree() const { return microsteps_per_deg_; }
  long long Position() const { return position_.load(); }  // microsteps from home

 private:
  // Called after every step; true stops the run.
  using StopAfterStep = std::function<bool()>;
  // Plays `times` (relative to now) in direction dir: on a worker thread for a real clock.
  Status Run(int dir, const std::vector<Nanos>& times, const StopAfterStep& stop);
  Status Play(int dir, const std::vector<Nanos>& times, const StopAfterStep& stop);
  // Steps at the homing rate until the index reads `want`; kFault when it never does.
  Status CrawlUntilIndex(int dir, bool want);

  TurntableConfig config_;
  std::unique_ptr<DigitalOutput> step_, dir_, enable_;
  std::unique_ptr<DigitalInput> index_;
  Clock& clock_;
  double microsteps_per_deg_;
  std::mutex move_mu_;                  // one motion at a time
  std::atomic<long long> position_{0};
  std::atomic<bool> halted_{false};
  std::atomic<bool> enabled_{false};
  std::atomic<Nanos> last_step_ns_{0};
  int dir_level_ = 0;                   // last DIR written: +1, -1, 0 = never
};

}  // namespace er::hal
