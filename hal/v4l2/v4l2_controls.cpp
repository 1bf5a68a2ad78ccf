#include "hal/v4l2/v4l2_controls.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace er::hal::v4l2 {
namespace {

const ControlInfo* Find(const ControlSet& offered, std::uint32_t id) {
  auto it = offered.find(id);
  return it == offered.end() ? nullptr : &it->second;
}

// Rounds to the control's step grid and clamps; `clamped` says whether the range cut it.
std::int64_t Fit(const ControlInfo& c, double value, bool& clamped) {
  const std::int64_t step = std::max<std::int64_t>(1, c.step);
  std::int64_t v = c.minimum + static_cast<std::int64_t>(std::llround((value - c.minimum) / step)) * step;
  const std::int64_t top = c.minimum + (c.maximum - c.minimum) / step * step;
  clamped = v < c.minimum || v > top;
  return std::clamp(v, c.minimum, top);
}

double Unity(const ControlInfo& c) {
  if (c.default_value > 0) return static_cast<double>(c.default_value);
  return static_cast<double>(std::max<std::int64_t>(1, c.minimum));
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

bool MenuHas(const ControlInfo& c, std::int64_t index) {
  if (c.menu.empty()) return index >= c.minimum && index <= c.maximum;
  return std::find(c.menu.begin(), c.menu.end(), index) != c.menu.end();
}

}  // namespace

const std::vector<std::uint32_t>& PlannedControlIds() {
  static const std::vector<std::uint32_t> ids = {
      V4L2_CID_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_AUTO_PRIORITY, V4L2_CID_EXPOSURE_ABSOLUTE,
      V4L2_CID_AUTOGAIN,      V4L2_CID_GAIN,                   V4L2_CID_ANALOGUE_GAIN,
      V4L2_CID_AUTO_WHITE_BALANCE, V4L2_CID_RED_BALANCE,       V4L2_CID_BLUE_BALANCE,
      V4L2_CID_WHITE_BALANCE_TEMPERATURE};
  return ids;
}

Status PlanControls(const CameraSettings& s, const ControlSet& offered, bool strict,
                    ControlPlan& plan) {
  plan = ControlPlan{};
  std::vector<std::string> strict_fields;
  auto note = [&](const std::string& field, const std::string& text) {
    plan.notes.push_back(field + ": " + text);
    strict_fields.push_back(field);
  };

  // Exposure.
  const ControlInfo* ae = Find(offered, V4L2_CID_EXPOSURE_AUTO);
  if (ae) {
    if (MenuHas(*ae, V4L2_EXPOSURE_MANUAL))
      plan.writes.push_back({ae->id, V4L2_EXPOSURE_MANUAL, "auto exposure off (manual)"});
    else
      note("exposure_us", "the device's auto exposure has no manual mode");
  }
  if (const ControlInfo* pr = Find(offered, V4L2_CID_EXPOSURE_AUTO_PRIORITY))
    plan.writes.push_back({pr->id, 0, "exposure priority off"});
  if (const ControlInfo* ex = Find(offered, V4L2_CID_EXPOSURE_ABSOLUTE)) {
    bool clamped = false;
    const std::int64_t v = Fit(*ex, s.exposure_us / 100.0, clamped);
    plan.exposure_us = static_cast<double>(v) * 100.0;
    plan.writes.push_back({ex->id, v, "exposure " + std::to_string(v) + " x 100 us"});
    if (clamped)
      note("exposure_us", Num(s.exposure_us) + " us is outside the device's " +
                              Num(ex->minimum * 100.0) + ".." + Num(ex->maximum * 100.0) +
                              " us; using " + Num(plan.exposure_us));
  } else {
    note("exposure_us", "the device has no EXPOSURE_ABSOLUTE control; exposure is the device's");
  }

  // Gain.
  if (const ControlInfo* ag = Find(offered, V4L2_CID_AUTOGAIN))
    plan.writes.push_back({ag->id, 0, "auto gain off"});
  const ControlInfo* g = Find(offered, V4L2_CID_GAIN);
  if (!g) g = Find(offered, V4L2_CID_ANALOGUE_GAIN);
  if (g) {
    bool clamped = false;
    const double unity = Unity(*g);
    const std::int64_t v = Fit(*g, s.gain * unity, clamped);
    plan.gain = static_cast<double>(v) / unity;
    plan.writes.push_back({g->id, v, g->name + " " + std::to_string(v)});
    if (clamped)
      note("gain", Num(s.gain) + " is outside the device's range; using " + Num(plan.gain));
  } else {
    plan.gain = 1;
    if (std::abs(s.gain - 1.0) > 1e-9) note("gain", "the device has no GAIN or ANALOGUE_GAIN control");
  }

  // White balance.
  if (const ControlInfo* awb = Find(offered, V4L2_CID_AUTO_WHITE_BALANCE))
    plan.writes.push_back({awb->id, 0, "auto white balance off"});
  const ControlInfo* red = Find(offered, V4L2_CID_RED_BALANCE);
  const ControlInfo* blue = Find(offered, V4L2_CID_BLUE_BALANCE);
  const double wg = s.white_balance[1];
  if (red && blue && wg > 0) {
    bool cr = false, cb = false;
    const double ur = Unity(*red), ub = Unity(*blue);
    const std::int64_t vr = Fit(*red, s.white_balance[0] / wg * ur, cr);
    const std::int64_t vb = Fit(*blue, s.white_balance[2] / wg * ub, cb);
    plan.writes.push_back({red->id, vr, "red balance " + std::to_string(vr)});
    plan.writes.push_back({blue->id, vb, "blue balance " + std::to_string(vb)});
    plan.software_gains = {wg, wg, wg};
    plan.white_balance = {vr / ur * wg, wg, vb / ub * wg};
    if (cr || cb) note("white_balance", "a gain is outside the device's red/blue balance range");
  } else {
    plan.software_gains = s.white_balance;
    plan.white_balance = s.white_balance;
    plan.notes.push_back(std::string("white_balance: no RED/BLUE_BALANCE controls; gains applied in software") +
                         (Find(offered, V4L2_CID_WHITE_BALANCE_TEMPERATURE)
                              ? " (the colour temperature stays where it is, fixed)"
                              : ""));
  }

  if (strict && !strict_fields.empty()) {
    std::string msg;
    for (const std::string& n : plan.notes) {
      if (n.rfind("white_balance: no RED", 0) == 0) continue;  // software WB honours the config
      msg += (msg.empty() ? "" : "; ") + n;
    }
    return {Code::kUnsupported, msg};
  }
  return Status::Ok();
}

}  // namespace er::hal::v4l2
