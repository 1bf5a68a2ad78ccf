#pragma once
// A camera through libcamera (Raspberry Pi CSI sensors, UVC): manual exposure time and analogue
// gain with AE and AWB off, colour gains, sensor timestamps. Built against Debian 12's libcamera
// 0.0.3; what differs between versions stays in libcamera_camera.cpp. The decisions are in
// libcamera_logic (tested without a camera). The libcamera headers stay out of this header.
#include <memory>
#include <string>

#include "common/rig_config.h"
#include "hal/camera.h"

namespace er::hal::libcam {

class LibcameraCamera final : public Camera {
 public:
  // Starts a CameraManager (one per process) and acquires the camera config.device names
  // ("" or "first": the first one listed).
  static Status Open(const CameraConfig& config, std::unique_ptr<Camera>& out);
  ~LibcameraCamera() override;

  std::string Name() const override;
  Status Configure(const CameraSettings& settings) override;
  Status Start() override;
  Status Stop() override;
  Status Capture(CameraFrame& out, Nanos timeout) override;

  // The ids of the cameras libcamera sees (tests skip without one).
  static Status ListCameras(std::vector<std::string>& ids);

  struct Impl;

 private:
  explicit LibcameraCamera(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace er::hal::libcam
