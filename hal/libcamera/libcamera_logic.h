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
  // libcamera 0.4 and later: automatic or manual, per control (0 auto, 1 manual). Where these
  // are offered, AeEnable alone leaves exposure or gain automatic.
  Range exposure_time_mode, analogue_gain_mode;
};

struct ControlPlan {
  bool ae_off = false;                           // set AeEnable = false
  bool exposure_manual = false;                  // set ExposureTimeMode = Manual
  bool gain_manual = false;                      // set AnalogueGainMode = Manual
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

// AeEnable off (when offered), ExposureTimeMode and AnalogueGainMode manual (when offered; AE
// counts as off with either), ExposureTime (us, clamped to its range), AnalogueGain (clamped), AwbEnable off,
// ColourGains = (R/G, B/G) with the G gain in software, or all three in software without
// ColourGains. Missing or clamped controls are notes; `strict` makes them kUnsupported.
Status PlanControls(const CameraSettings& settings, const ControlsOffered& offered, bool strict,
                    ControlPlan& plan);

// The earliest exposure start of a completed request. On a Raspberry Pi SensorTimestamp is when
// the first row is read out, not when it began to expose (libcamera documents the start): taking
// it as the start lets a frame exposed partly while the table moved pass the settle check. The
// first row began exposing one exposure time earlier, so that is subtracted (on a pipeline that
// stamps the true start this errs early, which only discards a frame more). Without
// SensorTimestamp the buffer's own timestamp (end of frame) minus exposure and one frame
// duration errs early too.
Nanos ExposureStartNs(std::optional<std::int64_t> sensor_timestamp_ns,
                      std::uint64_t buffer_timestamp_ns, double exposure_us,
                      Nanos frame_duration_ns);

// Which clock a camera stamps its frames on, found from the first frame rather than assumed:
// libcamera documents CLOCK_BOOTTIME, the Raspberry Pi pipeline delivers CLOCK_MONOTONIC, and the
// two differ by the time the board spent suspended. The rig's clock is CLOCK_MONOTONIC.
enum class StampClock { kMonotonic, kBoottime };
struct StampClockChoice {
  StampClock clock = StampClock::kMonotonic;
  Nanos to_monotonic_ns = 0;  // add to a stamp to put it on CLOCK_MONOTONIC
};
// `stamp_ns` came with a frame that completed just before both clocks were read; a stamp is
// plausible on a clock when it lies in [now - max_age_ns, now]. kIo when it fits neither.
Status ChooseStampClock(Nanos stamp_ns, Nanos monotonic_now_ns, Nanos boottime_now_ns,
                        Nanos max_age_ns, StampClockChoice& out);

// Whether a completed request's metadata shows the planned manual exposure and gain: the first
// frames after start still carry the automatic values. The sensor quantises exposure to whole
// lines and gain to its register steps, hence the tolerances; a value the metadata lacks cannot
// be checked and counts as applied.
struct AppliedTolerance {
  double exposure_us = 100;       // absolute: a few line times at any resolution
  double exposure_rel = 0.02;     // and relative, whichever is larger
  double gain_rel = 0.03;         // analogue gain steps are at most ~3% apart
};
bool ControlsApplied(const ControlPlan& plan, std::optional<double> metadata_exposure_us,
                     std::optional<double> metadata_gain, const AppliedTolerance& tol = {});

// A camera id from the config: "" or "first" picks the first camera libcamera lists.
bool WantsFirstCamera(const std::string& device);

}  // namespace er::hal::libcam
