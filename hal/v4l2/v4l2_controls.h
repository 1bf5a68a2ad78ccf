#pragma once
// Manual exposure, gain and white balance as V4L2 control writes, without a device: the plan is
// computed from the controls the device reported (VIDIOC_QUERYCTRL) and then written in order.
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/status.h"
#include "hal/camera.h"

namespace er::hal::v4l2 {

// One control as VIDIOC_QUERYCTRL / VIDIOC_QUERYMENU describe it.
struct ControlInfo {
  std::uint32_t id = 0;
  std::string name;
  std::int64_t minimum = 0;
  std::int64_t maximum = 0;
  std::int64_t step = 1;
  std::int64_t default_value = 0;
  std::vector<std::int64_t> menu;  // valid menu indices (menu controls only)
};
using ControlSet = std::map<std::uint32_t, ControlInfo>;  // by control id; absent = not offered

struct ControlWrite {
  std::uint32_t id = 0;
  std::int64_t value = 0;
  std::string what;  // for logs: "exposure 80 x 100 us"
};

struct ControlPlan {
  std::vector<ControlWrite> writes;   // in order: automatic modes off first, then the values
  std::vector<std::string> notes;     // what could not be honoured (logged; errors when strict)
  double exposure_us = 0;             // what the device will apply (0: left to the device)
  double gain = 1;
  std::array<double, 3> white_balance{1, 1, 1};  // device and software together
  std::array<double, 3> software_gains{1, 1, 1}; // applied to the RGB output by the backend
};

// The control ids a plan may use, for the ioctl layer to query.
const std::vector<std::uint32_t>& PlannedControlIds();

// Maps the settings onto the controls offered:
// - exposure: EXPOSURE_AUTO = manual, EXPOSURE_AUTO_PRIORITY = 0 (the frame rate may not vary),
//   EXPOSURE_ABSOLUTE in 100 us units, rounded to the control's step and clamped to its range;
// - gain: GAIN, else ANALOGUE_GAIN; AUTOGAIN off. V4L2 gains have device units: the control's
//   default counts as unity (1.0) and the value scales linearly from it;
// - white balance: AUTO_WHITE_BALANCE off; RED/BLUE_BALANCE scaled from their defaults by R/G and
//   B/G, the G gain in software; without them all three gains are applied in software (a
//   WHITE_BALANCE_TEMPERATURE control then stays at its current value, fixed).
// A missing or clamped control is a note; with `strict` the notes become a kUnsupported error
// naming the config fields.
Status PlanControls(const CameraSettings& settings, const ControlSet& offered, bool strict,
                    ControlPlan& plan);

}  // namespace er::hal::v4l2
