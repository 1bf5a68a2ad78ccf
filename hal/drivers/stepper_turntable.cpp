#include "hal/drivers/stepper_turntable.h"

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
                          config.gear_ratio / 360.0) {}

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
                              const StopAfterStep& stop) {
  const Nanos pulse_ns = static_cast<Nanos>(config_.pulse_us * 1e3);
  if (dir != dir_level_) {
    ER_RETURN_IF_ERROR(dir_->Set(dir > 0).Prefixed("turntable dir"));
    dir_level_ = dir;
    clock_.SleepFor(pulse_ns);  // DIR setup time before the first STEP edge
  }
  const Nanos start = clock_.Now();
  for (Nanos offset : times) {
    if (halted_) return {Code::kAborted, "turntable halted"};
    const Nanos t = start + offset;
    clock_.SleepUntil(t);
    ER_RETURN_IF_ERROR(step_->Set(true).Prefixed("turntable step"));
    position_ += dir;
    last_step_ns_ = t;
    clock_.SleepUntil(t + pulse_ns);
    ER_RETURN_IF_ERROR(step_->Set(false).Prefixed("turntable step"));
    if (stop && stop()) break;
  }
  return Status::Ok();
}

Status StepperTurntable::Run(int dir, const std::vector<Nanos>& times,
                             const StopAfterStep& stop) {
  if (clock_.IsVirtual()) return Play(dir, times, stop);
  Status status;
  std::thread worker([&] {
    TryRealTimePriority();
    status = Play(dir, times, stop);
  });
  worker.join();
  return status;
}

Status StepperTurntable::MoveTo(double angle_deg) {
  std::lock_guard<std::mutex> lock(move_mu_);
  if (halted_) return {Code::kAborted, "turntable halted"};
  if (!enabled_) return {Code::kInvalidArgument, "turntable: motor disabled (Enable first)"};
  const long long target = std::llround(angle_deg * microsteps_per_deg_);
  const long long delta = target - position_.load();
  if (delta == 0) return Status::Ok();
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
  const Nanos start = clock_.Now();
  ER_RETURN_IF_ERROR(Run(delta > 0 ? +1 : -1, times, nullptr));
  const Nanos took = clock_.Now() - start;
  if (took > timeout) {
    return {Code::kFault, "turntable: move took " + std::to_string(ToMs(took)) +
                              " ms, over timeout_ms (step thread starved?)"};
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
  // The window is [entry, exit - 1]; its middle is home.
  const double centre = 0.5 * static_cast<double>(entry + exit - 1);
  position_ = std::llround(static_cast<double>(exit) - centre);
  Log("stepper")->debug("homed: index window {} microsteps wide", exit - entry);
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
