#include "hal/sim/sim_table.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace er::hal::sim {
namespace {

// How the settling oscillation is shaped. A move ends with the mechanism ringing at kRingHz; the
// amplitude follows the move's peak speed (a faster table stores more energy in the belt/gear).
constexpr double kRingHz = 12.0;
constexpr double kAmplitudePerDps = 0.004;  // degrees of ringing per degree/second of speed
constexpr double kMaxAmplitudeDeg = 0.5;
// Pulses further apart than this belong to different moves (the table was at rest).
constexpr Nanos kNewMoveGapNs = 50 * kNsPerMs;

// Offset of a sim line from the config, or -1 when the key names no sim line.
int SimOffset(const RigConfig& c, const std::string& key, bool& active_low) {
  if (key.empty()) return -1;
  auto it = c.lines.find(key);
  if (it == c.lines.end() || it->second.backend != "sim") return -1;
  active_low = it->second.active_low;
  return it->second.offset;
}

double Wrap180(double deg) {
  double a = std::fmod(deg, 360.0);
  if (a > 180.0) a -= 360.0;
  if (a <= -180.0) a += 360.0;
  return a;
}

}  // namespace

SimTable::SimTable(const RigConfig& config, SimGpioChip& chip) : chip_(chip) {
  const TurntableConfig& t = config.turntable;
  deg_per_microstep_ = 360.0 / (static_cast<double>(t.steps_per_rev) * t.microsteps * t.gear_ratio);
  backlash_deg_ = std::max(0.0, config.sim.backlash_deg);
  eccentricity_deg_ = config.sim.eccentricity_deg;
  miss_every_ = std::max(0, config.sim.miss_step_every);
  settle_ms_ = t.settle_ms;
  dir_offset_ = SimOffset(config, t.dir_line, dir_active_low_);
  enable_offset_ = SimOffset(config, t.enable_line, enable_active_low_);
  index_offset_ = SimOffset(config, t.index_line, index_active_low_);
  const int step_offset = SimOffset(config, t.step_line, step_active_low_);
  if (index_offset_ >= 0) {
    index_asserted_ = std::fabs(Wrap180(angle_deg_)) <= kIndexHalfWidthDeg;
    chip_.InitInput(index_offset_, index_asserted_ != index_active_low_);
  }
  if (step_offset >= 0) chip_.Listen(step_offset, [this](bool v, Nanos at) { OnStep(v, at); });
}

bool SimTable::Logical(int offset, bool active_low) const {
  if (offset < 0) return true;  // no such line: treat as asserted (ENABLE tied on, DIR fixed)
  return chip_.OutputValue(offset) != active_low;
}

void SimTable::OnStep(bool value, Nanos t) {
  const bool level = value != step_active_low_;
  // Lock order is always table, then chip (the chip calls listeners without its lock).
  const bool enabled = Logical(enable_offset_, enable_active_low_);
  const int dir = Logical(dir_offset_, dir_active_low_) ? +1 : -1;
  std::lock_guard<std::mutex> lock(mu_);
  const bool rising = level && !step_level_;
  step_level_ = level;
  if (!rising || !enabled) return;

  ++pulses_;
  const Nanos gap = last_step_ns_ > 0 ? t - last_step_ns_ : kNewMoveGapNs + 1;
  if (gap > kNewMoveGapNs) {
    last_step_speed_dps_ = 0;
  } else if (gap > 0) {
    last_step_speed_dps_ =
        std::max(last_step_speed_dps_, deg_per_microstep_ / (static_cast<double>(gap) / 1e9));
  }
  last_step_ns_ = t;
  if (miss_every_ > 0 && pulses_ % miss_every_ == 0) {
    ++missed_;
    return;
  }
  if (last_dir_ != 0 && dir != last_dir_) backlash_left_deg_ = backlash_deg_;
  last_dir_ = dir;
  if (backlash_left_deg_ > 0) {
    // The motor turns but the play in the drive swallows the motion.
    backlash_left_deg_ -= deg_per_microstep_;
    return;
  }
  ++steps_;
  angle_deg_ += dir * deg_per_microstep_;
  UpdateIndex(t);
}

void SimTable::UpdateIndex(Nanos t) {
  if (index_offset_ < 0) return;
  const bool asserted = std::fabs(Wrap180(angle_deg_)) <= kIndexHalfWidthDeg;
  if (asserted == index_asserted_) return;
  index_asserted_ = asserted;
  chip_.DriveInput(index_offset_, asserted != index_active_low_, t);
}

double SimTable::TrueAngleAt(Nanos t) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (last_step_ns_ == 0 || t <= last_step_ns_) return angle_deg_;
  const double amplitude = std::min(kMaxAmplitudeDeg, kAmplitudePerDps * last_step_speed_dps_);
  // Decays so that even the largest ringing is below kSettledToleranceDeg after settle_ms.
  const double tau_s = std::max(settle_ms_, 1.0) / 1e3 /
                       std::log(kMaxAmplitudeDeg / (0.8 * kSettledToleranceDeg));
  const double dt = static_cast<double>(t - last_step_ns_) / 1e9;
  const double ring = amplitude * std::exp(-dt / tau_s) * std::cos(2 * std::numbers::pi * kRingHz * dt);
  return RunOut(angle_deg_) + last_dir_ * ring;  // overshoots in the direction of motion
}

double SimTable::RestAngle() const {
  std::lock_guard<std::mutex> lock(mu_);
  return RunOut(angle_deg_);
}

double SimTable::RunOut(double deg) const {
  // An eccentric drive: the output leads and lags the motor once per turn, zero at home.
  return deg + eccentricity_deg_ * std::sin(deg * std::numbers::pi / 180.0);
}

long long SimTable::StepsSeen() const {
  std::lock_guard<std::mutex> lock(mu_);
  return pulses_;
}

long long SimTable::StepsMissed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return missed_;
}

void SimTable::SetMissStepEvery(int n) {
  std::lock_guard<std::mutex> lock(mu_);
  miss_every_ = std::max(0, n);
}

Nanos SimTable::LastStepAt() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_step_ns_;
}

}  // namespace er::hal::sim
