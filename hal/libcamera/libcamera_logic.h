#pragma once
// The libcamera backend's decisions, without libcamera: which pixel format to ask for, the
// manual controls to put in every request, and the exposure start of a completed request.
// Plain types here so the logic is tested without a camera (or the library's headers).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/clock.h"
#include "common/status.h"
#include "hal/camera.h"

namespace er::hal::libcam {

// The configured format as libcamera names it, and what the buffer holds then. libcamera names
// formats by DRM fourcc, which counts bytes little-endian: its "BGR888" is R, G, B in memory.
struct FormatChoice {
  std::string libcamera_name;  // "BGR888" | "RGB888" | "YUYV" | "MJPEG"
  std::string native;          // what ToRgb24 reads: "RGB24" | "BGR24" | "YUYV" | "MJPG"
};
Status ChooseFormat(const std::string& configured, FormatChoice& out);

// A control as the camera's ControlInfoMap describes it (absent: not offered).
struct Range {
  bool present = false;
  double min = 0;
  double max = 0;
};
struct ControlsOffered {
  Range ae_enable, exposure_time_us, analogue_gain, awb_enable, colour_gains;
};

struct ControlPlan {
  bool ae_off = false;                           // set AeEnable = false
  bool awb_off = false;                          // set AwbEnable = false
  std::optional<std::int32_t> exposure_time_us;  // ExposureTime
  std::optional<float> analogue_gain;            // AnalogueGain
  std::optional<std::array<float, 2>> colour_gains;  // ColourGains (red, blue)
  std::array<double, 3> software_gains{1, 1, 1}; // applied to the RGB output
  double exposure_us = 0;                        // as it will be applied
  double gain = 1;
  std::array<double, 3> white_balance{1, 1, 1};
  std::vector<std::string> notes;                // what could not be honoured
};

// AeEnable off, ExposureTime (us, clamped to its range), AnalogueGain (clamped), AwbEnable off,
// ColourGains = (R/G, B/G) with the G gain in software, or all three in software without
// ColourGains. Missing or clamped controls are notes; `strict` makes them kUnsupported.
Status PlanControls(const CameraSettings& settings, const ControlsOffered& offered, bool strict,
                    ControlPlan& plan);

// SensorTimestamp is documented as the start of exposure of the sensor's first row; the
// pipeline handlers take it from the V4L2 buffer's CLOCK_MONOTONIC stamp (libcamera documents
// CLOCK_BOOTTIME, the same clock on a board that never suspends). Without it the buffer's own
// timestamp (end of frame) minus exposure and one frame duration errs early, as the sequencer
// needs.
Nanos ExposureStartNs(std::optional<std::int64_t> sensor_timestamp_ns,
                      std::uint64_t buffer_timestamp_ns, double exposure_us,
                      Nanos frame_duration_ns);

// A camera id from the config: "" or "first" picks the first camera libcamera lists.
bool WantsFirstCamera(const std::string& device);

}  // namespace er::hal::libcam
