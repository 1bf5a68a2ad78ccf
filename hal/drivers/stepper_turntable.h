#pragma once
// A stepper table on three digital lines (STEP, DIR, ENABLE) and an optional index sensor. Each
// move is precomputed as a trapezoidal profile of absolute step times and played by sleeping
// until each one (absolute clock_nanosleep on a RealClock, on its own thread with real-time
// priority when allowed). On a VirtualClock the profile plays inline: threads sleeping on a
// virtual clock would not be deterministic. Works on any DigitalOutput: gpiod or simulated.
//
// Lost steps: homing learns where the index edge lies in each direction; every index edge met
// during a move is compared with the step count there (once per revolution), a difference over
// index_tolerance_deg is logged, counted (MissedSteps) and the count corrected to the index,
// and the move finishes at the commanded angle of the corrected count. Steps lost before a
// reversal and steps lost after it cancel at the next crossing (the count is then right, but
// the losses go unseen), so a move that reverses after more than kReversalCheckDeg of travel
// since the last check first runs on to the index in the old direction, and is checked there.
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
  // A reversal after more unchecked travel than this is preceded by an index check.
  static constexpr double kReversalCheckDeg = 180.0;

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
  long long MissedSteps() const override { return missed_.load(); }
  // Index edges checked against the count, and how many of them needed a correction.
  int IndexChecks() const { return index_checks_.load(); }
  int IndexCorrections() const { return index_corrections_.load(); }
  // When `late_ns` is not null, each step appends how late (ns) the thread woke for it against
  // its intended time (benchmarks); call only between moves.
  void TraceStepTiming(std::vector<Nanos>* late_ns) { trace_ = late_ns; }

  double MicrostepsPerDegree() const { return microsteps_per_deg_; }
  long long Position() const { return position_.load(); }  // microsteps from home

 private:
  // Called after every step; true stops the run.
  using StopAfterStep = std::function<bool()>;
  // Plays `times` (relative to now) in direction dir: on a worker thread for a real clock.
  // `check_index`: compare index edges with the count (moves; not the homing crawls).
  Status Run(int dir, const std::vector<Nanos>& times, const StopAfterStep& stop,
             bool check_index = false);
  Status Play(int dir, const std::vector<Nanos>& times, const StopAfterStep& stop,
              bool check_index);
  // Reads the index edges queued since the last call; corrects the count at a rising edge that
  // is off. `step_ns` is when the step just made was due.
  void CheckIndexEdges(int dir, Nanos step_ns);
  void DrainIndexEdges();
  // One trapezoidal move of the count to `target` (microsteps).
  Status MoveSteps(long long target, double angle_deg);
  // Before a move in direction `dir`: runs on to the index in the old direction when the move
  // reverses after more than kReversalCheckDeg of unchecked travel; kFault when no index shows.
  Status CheckBeforeReversal(int dir);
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
  // Where the count says the index asserts, moving up (+1) and down (-1); valid once homed.
  bool homed_ = false;
  long long index_up_ = 0, index_down_ = 0;
  long long microsteps_per_rev_ = 0;
  long long index_tolerance_ = 0;       // microsteps
  long long unchecked_ = 0;             // microsteps travelled since the last index check
  std::atomic<long long> missed_{0};
  std::atomic<int> index_checks_{0}, index_corrections_{0};
  std::vector<Nanos>* trace_ = nullptr;
};

}  // namespace er::hal
