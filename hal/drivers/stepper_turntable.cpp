#include "hal/drivers/stepper_turntable.h"

#include <algorithm>

#include <pthread.h>
#include <sched.h>

#include <cmath>
#include <cstring>
#include <thread>

#include "common/log.h"
#include "hal/drivers/step_profile.h"

namespace er::hal {
namespace {

// Asks for SCHED_FIFO so step timing survives a busy board; says once when it is not allowed.
void TryRealTimePriority() {
  static std::atomic<bool> warned{false};
  sched_param param{};
  param.sched_priority = 50;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (err != 0 && !warned.exchange(true)) {
    Log("stepper")->warn("no real-time priority for the step thread ({}); step timing may jitter",
                         std::strerror(err));
  }
}

}  // namespace

StepperTurntable::StepperTurntable(const TurntableConfig& config,
                                   std::unique_ptr<DigitalOutput> step,
                                   std::unique_ptr<DigitalOutput> dir,
                                   std::unique_ptr<DigitalOutput> enable,
                                   std::unique_ptr<DigitalInput> index, Clock& clock)
    : config_(config),
      step_(std::move(step)),
      dir_(std::move(dir)),
      enable_(std::move(enable)),
      index_(std::move(index)),
      clock_(clock),
      microsteps_per_deg_(static_cast<double>(config.steps_per_rev) * config.microsteps *
                          config.gear_ratio / 360.0),
      microsteps_per_rev_(std::llround(microsteps_per_deg_ * 360.0)),
      index_tolerance_(std::llround(config.index_tolerance_deg * microsteps_per_deg_)) {}

Status StepperTurntable::Enable(bool on) {
  std::lock_guard<std::mutex> lock(move_mu_);
  if (enable_) ER_RETURN_IF_ERROR(enable_->Set(on).Prefixed("turntable enable"));
  enabled_ = on;
  if (on) halted_ = false;
  return Status::Ok();
}

void StepperTurntable::Halt() { halted_ = true; }

double StepperTurntable::MeasuredAngle() const {
  return static_cast<double>(position_.load()) / microsteps_per_deg_;
}

Status StepperTurntable::Play(int dir, const std::vector<Nanos>& times,
                              const StopAfterStep& stop, bool check_index) {
  const Nanos pulse_ns = static_cast<Nanos>(config_.pulse_us * 1e3);
  if (dir != dir_level_) {
    ER_RETURN_IF_ERROR(dir_->Set(dir > 0).Prefixed("turntable dir"));
    dir_level_ = dir;
    clock_.SleepFor(pulse_ns);  // DIR setup time before the first STEP edge
  }
  check_index = check_index && index_ && homed_;
  if (check_index) DrainIndexEdges();
  const Nanos start = clock_.Now();
  for (Nanos offset : times) {
    if (halted_) return {Code::kAborted, "turntable halted"};
    const Nanos t = start + offset;
    clock_.SleepUntil(t);
    if (trace_) trace_->push_back(clock_.Now() - t);
    ER_RETURN_IF_ERROR(step_->Set(true).Prefixed("turntable step"));
    // The high time counts from the edge actually made: a thread that woke late must still give
    // the driver its minimum pulse width, or the step may be lost.
    const Nanos high_at = std::max(t, clock_.Now());
    position_ += dir;
    ++unchecked_;
    last_step_ns_ = t;
    clock_.SleepUntil(high_at + pulse_ns);
    ER_RETURN_IF_ERROR(step_->Set(false).Prefixed("turntable step"));
    if (check_index) CheckIndexEdges(dir, t);
    if (stop && stop()) break;
  }
  return Status::Ok();
}

void StepperTurntable::DrainIndexEdges() {
  Edge e;
  for (int i = 0; i < 64 && index_->WaitEdge(0, e).ok(); ++i) {
  }
}

void StepperTurntable::CheckIndexEdges(int dir, Nanos step_ns) {
  Edge e;
  for (int i = 0; i < 16 && index_->WaitEdge(0, e).ok(); ++i) {
    if (!e.rising) continue;
    // An edge stamped before this step was due came from the count before it.
    const long long at = position_.load() - (e.timestamp < step_ns ? dir : 0);
    const long long expected = dir > 0 ? index_up_ : index_down_;
    const long long revs = std::llround(static_cast<double>(at - expected) /
                                        static_cast<double>(microsteps_per_rev_));
    const long long error = at - (expected + revs * microsteps_per_rev_);
    ++index_checks_;
    unchecked_ = 0;
    Log("stepper")->debug("index edge moving {} at count {} (expected {}): off by {} microsteps",
                          dir > 0 ? "up" : "down", at, expected + revs * microsteps_per_rev_,
                          error);
    if (std::llabs(error) <= index_tolerance_) continue;
    missed_ += std::llabs(error);
    ++index_corrections_;
    position_ -= error;
    Log("stepper")->warn(
        "index passed {} microsteps ({:.3f} deg) from where the step count put it: {} steps "
        "lost; count corrected to the index ({} lost since start)",
        error, static_cast<double>(error) / microsteps_per_deg_, std::llabs(error),
        missed_.load());
  }
}

Status StepperTurntable::Run(int dir, const std::vector<Nanos>& times,
                             const StopAfterStep& stop, bool check_index) {
  if (clock_.IsVirtual()) return Play(dir, times, stop, check_index);
  Status status;
  std::thread worker([&] {
    TryRealTimePriority();
    status = Play(dir, times, stop, check_index);
  });
  worker.join();
  return status;
}

Status StepperTurntable::MoveTo(double angle_deg) {
  std::lock_guard<std::mutex> lock(move_mu_);
  if (halted_) return {Code::kAborted, "turntable halted"};
  if (!enabled_) return {Code::kInvalidArgument, "turntable: motor disabled (Enable first)"};
  const long long target = std::llround(angle_deg * microsteps_per_deg_);
  if (target != position_.load())
    ER_RETURN_IF_ERROR(CheckBeforeReversal(target > position_.load() ? +1 : -1));
  // An index correction during a move leaves the count short of (or past) the target; the
  // next moves finish the job from the corrected count.
  for (int attempt = 0; attempt < 4; ++attempt) {
    if (position_.load() == target) return Status::Ok();
    ER_RETURN_IF_ERROR(MoveSteps(target, angle_deg));
  }
  if (position_.load() == target) return Status::Ok();
  return {Code::kFault, "turntable: the index keeps correcting the count on the way to " +
                            std::to_string(angle_deg) + " deg (sensor bouncing?)"};
}

Status StepperTurntable::MoveSteps(long long target, double angle_deg) {
  const long long delta = target - position_.load();
  const std::vector<Nanos> times =
      TrapezoidStepTimes(std::llabs(delta), config_.max_speed_dps * microsteps_per_deg_,
                         config_.accel_dps2 * microsteps_per_deg_);
  const Nanos planned = times.back();
  const Nanos timeout = Ms(config_.timeout_ms);
  if (planned > timeout) {
    return {Code::kInvalidArgument,
            "turntable: a move to " + std::to_string(angle_deg) + " deg takes " +
                std::to_string(ToMs(planned)) + " ms, over timeout_ms"};
  }
  Log("stepper")->debug("move {} -> {} microsteps ({:.3f} deg)", position_.load(), target,
                        angle_deg);
  const Nanos start = clock_.Now();
  ER_RETURN_IF_ERROR(Run(delta > 0 ? +1 : -1, times, nullptr, /*check_index=*/true));
  const Nanos took = clock_.Now() - start;
  if (took > timeout) {
    return {Code::kFault, "turntable: move took " + std::to_string(ToMs(took)) +
                              " ms, over timeout_ms (step thread starved?)"};
  }
  return Status::Ok();
}

Status StepperTurntable::CheckBeforeReversal(int dir) {
  if (!index_ || !homed_ || dir_level_ == 0 || dir == dir_level_) return Status::Ok();
  if (unchecked_ <= std::llround(kReversalCheckDeg * microsteps_per_deg_)) return Status::Ok();
  const int old_dir = dir_level_;
  const long long pos = position_.load();
  const long long edge = old_dir > 0 ? index_up_ : index_down_;
  // The next place, on in the old direction, where the count says the index asserts.
  const long long revs = static_cast<long long>(
      std::floor(static_cast<double>(pos - edge) / static_cast<double>(microsteps_per_rev_)));
  long long next = edge + revs * microsteps_per_rev_;  // <= pos
  if (old_dir > 0 && next <= pos) next += microsteps_per_rev_;
  if (old_dir < 0 && next == pos) next -= microsteps_per_rev_;
  // Past it by more than the count can plausibly be off, so the edge is met on the way.
  const long long margin =
      std::max(std::llround(2.0 * microsteps_per_deg_), 4 * index_tolerance_ + 1);
  const long long via = next + old_dir * margin;
  const double via_deg = static_cast<double>(via) / microsteps_per_deg_;
  Log("stepper")->debug("reversing after {:.1f} deg without an index check: on to the index at "
                        "{:.1f} deg first",
                        static_cast<double>(unchecked_) / microsteps_per_deg_, via_deg);
  const int checks = index_checks_.load();
  ER_RETURN_IF_ERROR(MoveSteps(via, via_deg));
  if (index_checks_.load() == checks) {
    return {Code::kFault, "turntable: no index edge within " +
                              std::to_string(static_cast<double>(margin) / microsteps_per_deg_) +
                              " deg of where the step count put it (sensor failed, or the table "
                              "lost more steps than that)"};
  }
  return Status::Ok();
}

Status StepperTurntable::CrawlUntilIndex(int dir, bool want) {
  const double dps = std::min(kHomingSpeedDps, config_.max_speed_dps);
  const auto max_steps = static_cast<long long>(std::ceil(kHomingSearchDeg * microsteps_per_deg_));
  bool reached = false;
  Status read_status;
  auto at_index = [&] {
    bool v = false;
    read_status = index_->Read(v);
    reached = read_status.ok() && v == want;
    return reached || !read_status.ok();
  };
  ER_RETURN_IF_ERROR(Run(dir, ConstantStepTimes(max_steps, dps * microsteps_per_deg_), at_index));
  ER_RETURN_IF_ERROR(read_status.Prefixed("turntable index"));
  if (!reached) {
    return {Code::kFault, std::string("turntable: index never ") +
                              (want ? "asserted" : "released") + " within " +
                              std::to_string(kHomingSearchDeg) + " deg"};
  }
  return Status::Ok();
}

Status StepperTurntable::Home() {
  if (!index_) return {Code::kUnsupported, "turntable has no index sensor"};
  std::lock_guard<std::mutex> lock(move_mu_);
  if (halted_) return {Code::kAborted, "turntable halted"};
  if (!enabled_) return {Code::kInvalidArgument, "turntable: motor disabled (Enable first)"};
  bool on_index = false;
  ER_RETURN_IF_ERROR(index_->Read(on_index).Prefixed("turntable index"));
  // Always cross the window in the same direction, so backlash is the same every time.
  if (on_index) ER_RETURN_IF_ERROR(CrawlUntilIndex(-1, false));
  ER_RETURN_IF_ERROR(CrawlUntilIndex(+1, true));
  const long long entry = position_.load();
  ER_RETURN_IF_ERROR(CrawlUntilIndex(+1, false));
  const long long exit = position_.load();
  // Back onto the window from above: where the index asserts moving down, with the drive's
  // backlash taken up as it is in any downward move (the once-per-revolution check needs it).
  ER_RETURN_IF_ERROR(CrawlUntilIndex(-1, true));
  const long long down = position_.load();
  // Up and out of the window again, so the table ends approached from below as every forward
  // scan move approaches; the index releases where it did the first time, so the count is
  // re-anchored there (the backlash the two reversals swallowed drops out).
  ER_RETURN_IF_ERROR(CrawlUntilIndex(+1, false));
  // The window is [entry, exit - 1]; its middle is home.
  const double centre = 0.5 * static_cast<double>(entry + exit - 1);
  const long long shift = std::llround(static_cast<double>(exit) - centre) - exit;
  index_up_ = entry + shift;
  index_down_ = down + shift;
  position_ = exit + shift;
  unchecked_ = 0;
  homed_ = true;
  Log("stepper")->debug("homed: index window {} microsteps wide; asserts at {} going up, {} "
                        "going down",
                        exit - entry, index_up_, index_down_);
  return Status::Ok();
}

Status StepperTurntable::WaitSettled(Nanos& settled_ns) {
  const Nanos last = last_step_ns_.load();
  if (last == 0) {
    settled_ns = clock_.Now();
    return Status::Ok();
  }
  settled_ns = last + Ms(config_.settle_ms);
  clock_.SleepUntil(settled_ns);
  return Status::Ok();
}

}  // namespace er::hal
