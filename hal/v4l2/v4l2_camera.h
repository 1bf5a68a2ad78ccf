#pragma once
// A V4L2 capture device (a UVC webcam, a CSI bridge with a single-planar video node, vivid):
// format negotiation, mmap streaming, poll with a timeout, CLOCK_MONOTONIC timestamps and manual
// controls. The decisions live in v4l2_format/v4l2_controls/v4l2_timing (tested without a
// device); this class is the thin ioctl layer over them. Frames are always delivered as RGB24.
#include <memory>
#include <string>
#include <vector>

#include "common/rig_config.h"
#include "hal/camera.h"
#include "hal/drivers/frame_sequence.h"
#include "hal/drivers/pixel_convert.h"
#include "hal/v4l2/v4l2_controls.h"
#include "hal/v4l2/v4l2_timing.h"

namespace er::hal::v4l2 {

class V4l2Camera final : public Camera {
 public:
  // Opens config.device and checks it is a streaming video capture node.
  static Status Open(const CameraConfig& config, std::unique_ptr<Camera>& out);
  ~V4l2Camera() override;

  std::string Name() const override { return "v4l2:" + path_; }
  Status Configure(const CameraSettings& settings) override;
  Status Start() override;
  Status Stop() override;
  Status Capture(CameraFrame& out, Nanos timeout) override;

 private:
  struct Buffer {
    void* addr = nullptr;
    std::size_t length = 0;
  };
  V4l2Camera(int fd, std::string path, std::string card, const CameraConfig& config);
  Status Ioctl(unsigned long request, void* arg, const char* what) const;
  Status QueryControls(ControlSet& out) const;
  Status ApplyControls(const ControlPlan& plan);
  std::string SizesOffered(std::uint32_t fourcc) const;
  // Asks for the frame interval that holds the exposure (ChooseFrameInterval), when the driver
  // lets the interval be set.
  Status SetFrameInterval(std::uint32_t fourcc, int width, int height, double exposure_us);
  Nanos FrameInterval() const;
  void ReleaseBuffers();

  int fd_ = -1;
  std::string path_;
  std::string card_;
  int buffer_count_ = 4;
  bool strict_controls_ = false;
  CameraSettings settings_;
  bool configured_ = false;
  bool streaming_ = false;
  std::uint32_t fourcc_ = 0;
  int bytes_per_line_ = 0;
  YuvEncoding yuv_;                  // from the negotiated format (YUYV)
  Nanos frame_interval_ns_ = 0;
  double timing_exposure_us_ = 0;  // what ExposureStartNs subtracts from an end-of-frame stamp
  ControlPlan plan_;
  std::vector<Buffer> buffers_;
  SequenceTracker sequence_;
};

}  // namespace er::hal::v4l2
