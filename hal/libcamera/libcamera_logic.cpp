#include "hal/libcamera/libcamera_logic.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace er::hal::libcam {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

double Clamp(const Range& r, double v, bool& clamped) {
  const double c = std::clamp(v, r.min, std::max(r.min, r.max));
  clamped = std::abs(c - v) > 1e-9 * std::max(1.0, std::abs(v));
  return c;
}

}  // namespace

Status ChooseFormat(const std::string& configured, FormatChoice& out) {
  if (configured == "RGB24") out = {"BGR888", "RGB24"};
  else if (configured == "BGR24") out = {"RGB888", "BGR24"};
  else if (configured == "YUYV") out = {"YUYV", "YUYV"};
  else if (configured == "MJPG") out = {"MJPEG", "MJPG"};
  else
    return {Code::kUnsupported, "pixel_format: " + configured + " has no libcamera equivalent"};
  return Status::Ok();
}

Status PlanControls(const CameraSettings& s, const ControlsOffered& o, bool strict,
                    ControlPlan& plan) {
  plan = ControlPlan{};
  std::vector<std::string> hard;
  auto note = [&](const std::string& text, bool counts) {
    plan.notes.push_back(text);
    if (counts) hard.push_back(text);
  };
  plan.ae_off = o.ae_enable.present;
  plan.exposure_manual = o.exposure_time_mode.present;
  plan.gain_manual = o.analogue_gain_mode.present;
  if (!plan.ae_off && !plan.exposure_manual)
    note("exposure_us: the camera has neither AeEnable nor ExposureTimeMode", true);
  if (o.exposure_time_us.present) {
    bool clamped = false;
    const double v = Clamp(o.exposure_time_us, s.exposure_us, clamped);
    plan.exposure_time_us = static_cast<std::int32_t>(std::lround(v));
    plan.exposure_us = *plan.exposure_time_us;
    if (clamped)
      note("exposure_us: " + Num(s.exposure_us) + " us is outside the camera's " +
               Num(o.exposure_time_us.min) + ".." + Num(o.exposure_time_us.max) + " us; using " +
               Num(plan.exposure_us), true);
  } else {
    note("exposure_us: the camera has no ExposureTime control", true);
  }
  if (o.analogue_gain.present) {
    bool clamped = false;
    plan.analogue_gain = static_cast<float>(Clamp(o.analogue_gain, s.gain, clamped));
    plan.gain = *plan.analogue_gain;
    if (clamped)
      note("gain: " + Num(s.gain) + " is outside the camera's " + Num(o.analogue_gain.min) + ".." +
               Num(o.analogue_gain.max) + "; using " + Num(plan.gain), true);
  } else {
    note("gain: the camera has no AnalogueGain control", std::abs(s.gain - 1) > 1e-9);
  }
  if (o.awb_enable.present) plan.awb_off = true;
  const double g = s.white_balance[1];
  if (o.colour_gains.present && g > 0) {
    bool cr = false, cb = false;
    const double r = Clamp(o.colour_gains, s.white_balance[0] / g, cr);
    const double b = Clamp(o.colour_gains, s.white_balance[2] / g, cb);
    plan.colour_gains = std::array<float, 2>{static_cast<float>(r), static_cast<float>(b)};
    plan.software_gains = {g, g, g};
    plan.white_balance = {r * g, g, b * g};
    if (cr || cb) note("white_balance: a gain is outside the camera's ColourGains range", true);
  } else {
    plan.software_gains = s.white_balance;
    plan.white_balance = s.white_balance;
    // Fixed either way; an AWB that cannot be turned off would not be.
    note("white_balance: no ColourGains control; gains applied in software", !o.awb_enable.present);
  }
  if (strict && !hard.empty()) {
    std::string msg;
    for (const std::string& h : hard) msg += (msg.empty() ? "" : "; ") + h;
    return {Code::kUnsupported, msg};
  }
  return Status::Ok();
}

Nanos ExposureStartNs(std::optional<std::int64_t> sensor_timestamp_ns,
                      std::uint64_t buffer_timestamp_ns, double exposure_us,
                      Nanos frame_duration_ns) {
  const Nanos exposure_ns = static_cast<Nanos>(std::llround(std::max(0.0, exposure_us) * 1e3));
  if (sensor_timestamp_ns && *sensor_timestamp_ns > 0) return *sensor_timestamp_ns - exposure_ns;
  return static_cast<Nanos>(buffer_timestamp_ns) - exposure_ns - std::max<Nanos>(0, frame_duration_ns);
}

Status ChooseStampClock(Nanos stamp_ns, Nanos monotonic_now_ns, Nanos boottime_now_ns,
                        Nanos max_age_ns, StampClockChoice& out) {
  auto fits = [&](Nanos now) { return stamp_ns <= now && stamp_ns >= now - max_age_ns; };
  if (fits(monotonic_now_ns)) {
    out = {StampClock::kMonotonic, 0};
    return Status::Ok();
  }
  if (fits(boottime_now_ns)) {
    out = {StampClock::kBoottime, monotonic_now_ns - boottime_now_ns};
    return Status::Ok();
  }
  return {Code::kIo, "camera: a frame's timestamp " + Num(static_cast<double>(stamp_ns) * 1e-9) +
                         " s is on neither CLOCK_MONOTONIC (now " +
                         Num(static_cast<double>(monotonic_now_ns) * 1e-9) + " s) nor CLOCK_BOOTTIME (now " +
                         Num(static_cast<double>(boottime_now_ns) * 1e-9) +
                         " s): the settle check cannot trust it"};
}

bool ControlsApplied(const ControlPlan& plan, std::optional<double> metadata_exposure_us,
                     std::optional<double> metadata_gain, const AppliedTolerance& tol) {
  if (plan.exposure_time_us && metadata_exposure_us) {
    const double want = *plan.exposure_time_us;
    if (std::abs(*metadata_exposure_us - want) > std::max(tol.exposure_us, tol.exposure_rel * want))
      return false;
  }
  if (plan.analogue_gain && metadata_gain) {
    const double want = *plan.analogue_gain;
    if (std::abs(*metadata_gain - want) > tol.gain_rel * want) return false;
  }
  return true;
}

bool WantsFirstCamera(const std::string& device) { return device.empty() || device == "first"; }

}  // namespace er::hal::libcam
