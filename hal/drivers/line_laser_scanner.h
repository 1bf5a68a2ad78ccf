#pragma once
// A line-laser triangulation scanner from the colour camera and a laser on a digital line. One
// Scan() takes a laser-off and a laser-on frame at the current table stop, finds the stripe in
// their difference (one sub-pixel peak per image row for a vertical stripe, per column for a
// horizontal one), and intersects each peak's pixel ray with the calibrated laser plane. The
// points go into the scanner's organised rows x cols grid (calibration.scanner: each point in
// the cell its scanner-frame projection falls in), so the range pass spools the same frames as
// the simulated scanner; one stop gives one profile, so a line-laser range pass wants many
// stops (e.g. 400 at 0.9 degrees).
#include <memory>
#include <string>
#include <vector>

#include "common/clock.h"
#include "common/geometry.h"
#include "common/rig_config.h"
#include "hal/camera.h"
#include "hal/digital_line.h"
#include "hal/range_scanner.h"

namespace er::hal {

struct LineLaserOptions {
  bool vertical_stripe = true;        // one peak per image row (else per image column)
  double peak_threshold = 20.0;       // least on-minus-off difference (0-255) of a peak
  int peak_window = 3;                // pixels either side of the maximum in the centroid
  Vec3 plane_normal_cam{1, 0, 0};     // laser plane n.X + d = 0 in the camera frame (unit n)
  double plane_d = 0.0;               // metres
  Intrinsics camera;                  // calibrated colour camera (scaled to the frame size)
  Intrinsics grid;                    // the scanner's output grid (rows x cols)
  Pose3 scanner_from_cam = Pose3::Identity();
  CameraSettings camera_settings;     // exposure etc. for both frames of a pair
  Nanos frame_timeout_ns = 2 * kNsPerSec;
  int max_stale_frames = 16;          // frames exposed before the laser switched, per frame
  // From the rig-config: range_scanner.*, calibration.laser, camera.*, calibration.
  static LineLaserOptions FromConfig(const RigConfig& config);
  Status Check() const;
};

// The sub-pixel peak of `n` values spaced `stride` apart: the centre of mass of (value -
// threshold / 2) over the window around the maximum, in sample units (0 = first sample's
// centre). False when the maximum is under the threshold.
bool FindStripePeak(const float* values, int n, int stride, double threshold, int window,
                    double& pos, double& peak);
// max over channels of (on - off), clamped at 0, one float per pixel; RGB24, BGR24 or YUYV (Y).
Status StripeDifference(const CameraFrame& on, const CameraFrame& off, std::vector<float>& diff);
// The point (camera frame) where the ray through pixel (u, v) meets the plane; false when the
// ray is parallel to it or meets it behind the camera.
bool TriangulatePixel(const Intrinsics& k, const Vec3& n, double d, double u, double v, Vec3& out);

class LineLaserScanner final : public RangeScanner {
 public:
  // `camera` must outlive the scanner (the factory owns both; the scanner is destroyed first).
  LineLaserScanner(const LineLaserOptions& options, Camera& camera,
                   std::unique_ptr<DigitalOutput> laser, Clock& clock);
  std::string Name() const override { return "line-laser"; }
  // Starts the camera, takes the pair, stops the camera; the laser is off when it returns.
  Status Scan(RangeCapture& out) override;
  // Builds the range image from a laser-on and a laser-off frame (public for tests).
  Status Triangulate(const CameraFrame& on, const CameraFrame& off, RangeScan& out) const;

 private:
  // A frame whose exposure began after `after_ns` (the laser switch).
  Status FreshFrame(Nanos after_ns, CameraFrame& frame);
  Status Pair(CameraFrame& off, CameraFrame& on, Nanos& capture_ns);

  LineLaserOptions options_;
  Camera& camera_;
  std::unique_ptr<DigitalOutput> laser_;
  Clock& clock_;
};

}  // namespace er::hal
