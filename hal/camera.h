#pragma once
// A colour camera that streams frames: V4L2, libcamera or the simulated scene.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/clock.h"
#include "common/status.h"
#include "hal/device.h"

namespace er::hal {

struct CameraSettings {
  int width = 640;
  int height = 480;
  std::string pixel_format = "RGB24";
  double exposure_us = 8000;   // manual, fixed for a pass
  double gain = 1.0;           // analogue gain
  std::array<double, 3> white_balance{1, 1, 1};  // manual R, G, B gains
};

struct CameraFrame {
  std::vector<std::uint8_t> data;  // packed pixels in `pixel_format`
  int width = 0;
  int height = 0;
  std::string pixel_format;
  Nanos exposure_start_ns = 0;     // CLOCK_MONOTONIC start of exposure
  std::int64_t sequence = 0;       // the device's own frame counter (gaps mean dropped frames)
  double exposure_us = 0;          // as applied by the device
  double gain = 1;
  std::array<double, 3> white_balance{1, 1, 1};
};

// How many frames in a row may have been exposed before some moment (the table settling, a light
// or laser switching) without the camera being at fault: every buffer the driver had filled by
// then and the one in flight, as many again in case the stream was restarted meanwhile, and a
// margin of six. A fixed limit below the buffer count would fault every stop of a rig with many
// buffers. 16 for the default 4 buffers.
constexpr int StaleFrameLimit(int buffers) { return 2 * (buffers + 1) + 6; }

class Camera : public Device {
 public:
  // Applies the settings; the backend reports what it could not honour as an error.
  virtual Status Configure(const CameraSettings& settings) = 0;
  virtual Status Start() = 0;
  virtual Status Stop() = 0;
  // The next frame from the stream; kTimeout when none came in time.
  virtual Status Capture(CameraFrame& out, Nanos timeout) = 0;
};

}  // namespace er::hal
