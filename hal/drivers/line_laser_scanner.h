#pragma once
// A line-laser triangulation scanner from the colour camera and one or more lasers, each on a
// digital line. One Scan() takes one all-lasers-off frame and then one frame per laser (that
// laser alone on) at the current table stop, finds each laser's stripe in its frame's
// difference to the off frame (up to peaks_per_line sub-pixel peaks per image row for a
// vertical stripe, per column for a horizontal one), and intersects each peak's pixel ray with that laser's
// calibrated plane. Each laser gives one profile per stop (the layout is in
// common/range_scan.h), so a line-laser range pass wants many stops (e.g. 400 at 0.9 degrees).
#include <memory>
#include <string>
#include <vector>

#include "common/clock.h"
#include "common/geometry.h"
#include "common/rig_config.h"
#include "common/stripe_peak.h"
#include "hal/camera.h"
#include "hal/digital_line.h"
#include "hal/range_scanner.h"

namespace er::hal {

// One laser's calibrated light plane n.X + d = 0 in the camera frame.
struct LaserPlane {
  std::string line;                   // the line that switches it ($.range_scanner.lasers)
  Vec3 normal_cam{1, 0, 0};           // unit
  double d = 0.0;                     // metres
};

struct LineLaserOptions {
  bool vertical_stripe = true;        // one peak per image row (else per image column)
  double peak_threshold = 20.0;       // least on-minus-off difference (0-255) of a peak
  int peak_window = 3;                // pixels either side of the maximum in the centroid
  int peaks_per_line = 2;             // stripe peaks kept per image row (column): the grid's columns
  std::vector<LaserPlane> lasers;     // in the order their profiles are taken
  Intrinsics camera;                  // calibrated colour camera (scaled to the frame size)
  Pose3 scanner_from_cam = Pose3::Identity();  // the profiles' frame
  CameraSettings camera_settings;     // exposure etc. for both frames of a pair
  Nanos frame_timeout_ns = 2 * kNsPerSec;
  int max_stale_frames = 16;          // frames exposed before the laser switched, per frame
  // From the rig-config: range_scanner.*, calibration.lasers, camera.*, calibration.
  static LineLaserOptions FromConfig(const RigConfig& config);
  Status Check() const;
};

// max over channels of (on - off), clamped at 0, one float per pixel; RGB24, BGR24 or YUYV (Y).
Status StripeDifference(const CameraFrame& on, const CameraFrame& off, std::vector<float>& diff);
// The point (camera frame) where the ray through pixel (u, v) meets the plane; false when the
// ray is parallel to it or meets it behind the camera.
bool TriangulatePixel(const Intrinsics& k, const Vec3& n, double d, double u, double v, Vec3& out);

class LineLaserScanner final : public RangeScanner {
 public:
  // `camera` must outlive the scanner (the factory owns both; the scanner is destroyed first).
  // `lasers` are the lines of options.lasers, in the same order.
  LineLaserScanner(const LineLaserOptions& options, Camera& camera,
                   std::vector<std::unique_ptr<DigitalOutput>> lasers, Clock& clock);
  std::string Name() const override { return "line-laser"; }
  // Starts the camera, takes the off frame and one frame per laser, stops the camera; every
  // laser is off when it returns. One capture per laser.
  Status Scan(std::vector<RangeCapture>& out) override;
  std::vector<std::string> Lasers() const override;
  Status SetLaser(const std::string& line, bool on, Nanos& switched_ns) override;
  // Laser `laser`'s profile from its laser-on frame and the laser-off frame (public for tests).
  Status Triangulate(int laser, const CameraFrame& on, const CameraFrame& off,
                     RangeScan& out) const;

 private:
  // A frame whose exposure began after `after_ns` (the laser switch).
  Status FreshFrame(Nanos after_ns, CameraFrame& frame);
  // Switches laser `on` (-1: none) alone on and takes a frame exposed after the switch.
  Status FrameWith(int on, CameraFrame& frame, Nanos& switched_ns);
  Status AllOff();

  LineLaserOptions options_;
  Camera& camera_;
  std::vector<std::unique_ptr<DigitalOutput>> lasers_;
  Clock& clock_;
};

}  // namespace er::hal
