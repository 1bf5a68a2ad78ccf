#include "hal/drivers/line_laser_scanner.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/log.h"

namespace er::hal {
namespace {

// Camera restarts allowed per frame of a pair before the scan fails.
constexpr int kMaxRestarts = 3;

}  // namespace

LineLaserOptions LineLaserOptions::FromConfig(const RigConfig& config) {
  LineLaserOptions o;
  const RangeScannerConfig& rs = config.range_scanner;
  o.vertical_stripe = rs.stripe != "horizontal";
  o.peak_threshold = rs.peak_threshold;
  o.peak_window = rs.peak_window;
  const std::vector<double>& p = config.calibration.laser_plane_cam;
  if (p.size() == 4) {
    const Vec3 n(p[0], p[1], p[2]);
    const double len = n.norm();
    if (len > 0) {
      o.plane_normal_cam = n / len;
      o.plane_d = p[3] / len;
    }
  }
  o.camera = config.calibration.camera;
  o.grid = config.calibration.scanner.Scaled(rs.cols, rs.rows);
  o.scanner_from_cam =
      config.calibration.scanner_from_table * config.calibration.cam_from_table.inverse();
  const CameraConfig& cc = config.camera;
  o.camera_settings.width = cc.width;
  o.camera_settings.height = cc.height;
  o.camera_settings.pixel_format = cc.pixel_format;
  o.camera_settings.exposure_us = cc.exposure_us;
  o.camera_settings.gain = cc.gain;
  for (std::size_t i = 0; i < 3 && i < cc.white_balance.size(); ++i)
    o.camera_settings.white_balance[i] = cc.white_balance[i];
  o.frame_timeout_ns = Ms(cc.timeout_ms);
  return o;
}

Status LineLaserOptions::Check() const {
  if (std::fabs(plane_normal_cam.norm() - 1.0) > 1e-6)
    return {Code::kInvalidArgument, "line-laser: the laser plane normal must be a unit vector"};
  if (!(peak_threshold > 0)) return {Code::kInvalidArgument, "line-laser: peak_threshold > 0"};
  if (peak_window < 1) return {Code::kInvalidArgument, "line-laser: peak_window >= 1"};
  if (grid.width < 1 || grid.height < 1)
    return {Code::kInvalidArgument, "line-laser: empty output grid"};
  if (frame_timeout_ns <= 0) return {Code::kInvalidArgument, "line-laser: frame timeout > 0"};
  return Status::Ok();
}

bool FindStripePeak(const float* values, int n, int stride, double threshold, int window,
                    double& pos, double& peak) {
  int best = -1;
  float best_v = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < n; ++i) {
    const float v = values[static_cast<std::size_t>(i) * stride];
    if (v > best_v) {
      best_v = v;
      best = i;
    }
  }
  if (best < 0 || best_v < threshold) return false;
  const double floor = 0.5 * threshold;
  double sw = 0, swx = 0;
  for (int i = std::max(0, best - window); i <= std::min(n - 1, best + window); ++i) {
    const double w = values[static_cast<std::size_t>(i) * stride] - floor;
    if (w <= 0) continue;
    sw += w;
    swx += w * i;
  }
  if (sw <= 0) return false;
  pos = swx / sw;
  peak = best_v;
  return true;
}

Status StripeDifference(const CameraFrame& on, const CameraFrame& off, std::vector<float>& diff) {
  if (on.width != off.width || on.height != off.height || on.pixel_format != off.pixel_format)
    return {Code::kInvalidArgument, "line-laser: the laser-on and laser-off frames differ in format"};
  const std::size_t pixels = static_cast<std::size_t>(on.width) * on.height;
  int bpp = 0;
  if (on.pixel_format == "RGB24" || on.pixel_format == "BGR24") bpp = 3;
  else if (on.pixel_format == "YUYV") bpp = 2;
  else return {Code::kUnsupported, "line-laser: pixel format " + on.pixel_format + " (use RGB24, BGR24 or YUYV)"};
  if (on.data.size() < pixels * bpp || off.data.size() < pixels * bpp)
    return {Code::kInvalidArgument, "line-laser: short frame"};
  diff.assign(pixels, 0.0f);
  for (std::size_t i = 0; i < pixels; ++i) {
    int best = 0;
    if (bpp == 3) {
      for (int c = 0; c < 3; ++c)
        best = std::max(best, static_cast<int>(on.data[i * 3 + c]) - off.data[i * 3 + c]);
    } else {
      best = static_cast<int>(on.data[i * 2]) - off.data[i * 2];  // Y of each pixel
    }
    diff[i] = static_cast<float>(best);
  }
  return Status::Ok();
}

bool TriangulatePixel(const Intrinsics& k, const Vec3& n, double d, double u, double v, Vec3& out) {
  const Vec3 ray = k.Unproject(u, v);
  const double denom = n.dot(ray);
  if (std::fabs(denom) < 1e-9) return false;
  const double t = -d / denom;
  if (t <= 0) return false;
  out = t * ray;
  return true;
}

LineLaserScanner::LineLaserScanner(const LineLaserOptions& options, Camera& camera,
                                   std::unique_ptr<DigitalOutput> laser, Clock& clock)
    : options_(options), camera_(camera), laser_(std::move(laser)), clock_(clock) {}

Status LineLaserScanner::Triangulate(const CameraFrame& on, const CameraFrame& off,
                                     RangeScan& out) const {
  std::vector<float> diff;
  ER_RETURN_IF_ERROR(StripeDifference(on, off, diff));
  const Intrinsics k = options_.camera.Scaled(on.width, on.height);
  const Intrinsics& grid = options_.grid;
  out.Resize(grid.height, grid.width);
  std::vector<float> depth(out.points.size(), std::numeric_limits<float>::infinity());
  const int lines = options_.vertical_stripe ? on.height : on.width;
  const int n = options_.vertical_stripe ? on.width : on.height;
  const int stride = options_.vertical_stripe ? 1 : on.width;
  for (int line = 0; line < lines; ++line) {
    const std::size_t first = options_.vertical_stripe
                                  ? static_cast<std::size_t>(line) * on.width
                                  : static_cast<std::size_t>(line);
    double pos = 0, peak = 0;
    if (!FindStripePeak(diff.data() + first, n, stride, options_.peak_threshold,
                        options_.peak_window, pos, peak))
      continue;
    // Pixel centres sit at index + 0.5 (common/geometry.h).
    const double u = options_.vertical_stripe ? pos + 0.5 : line + 0.5;
    const double v = options_.vertical_stripe ? line + 0.5 : pos + 0.5;
    Vec3 p_cam;
    if (!TriangulatePixel(k, options_.plane_normal_cam, options_.plane_d, u, v, p_cam)) continue;
    const Vec3 p = options_.scanner_from_cam * p_cam;
    if (p.z() <= 0) continue;
    const Eigen::Vector2d g = grid.Project(p);
    const int col = static_cast<int>(std::floor(g.x()));
    const int row = static_cast<int>(std::floor(g.y()));
    if (col < 0 || row < 0 || col >= grid.width || row >= grid.height) continue;
    const std::size_t cell = out.Index(row, col);
    if (p.z() >= depth[cell]) continue;  // two peaks in one cell: keep the nearer
    depth[cell] = static_cast<float>(p.z());
    out.points[cell] = p.cast<float>();
    out.reflectance[cell] = static_cast<float>(std::clamp(peak / 255.0, 0.0, 1.0));
    out.valid[cell] = 1;
  }
  return Status::Ok();
}

Status LineLaserScanner::FreshFrame(Nanos after_ns, CameraFrame& frame) {
  int restarts = 0, stale = 0;
  for (;;) {
    Status s = camera_.Capture(frame, options_.frame_timeout_ns);
    if (s.code() == Code::kTimeout) {
      if (++restarts > kMaxRestarts)
        return {Code::kFault, "line-laser: no camera frame after " + std::to_string(kMaxRestarts) +
                                  " restarts: " + s.message()};
      Log("laser")->warn("line-laser: {}; restarting the camera", s.message());
      (void)camera_.Stop();
      ER_RETURN_IF_ERROR(camera_.Start().Prefixed("line-laser: camera restart"));
      continue;
    }
    ER_RETURN_IF_ERROR(s.Prefixed("line-laser: camera"));
    // A frame exposed while the laser was still switching would mix both states.
    if (frame.exposure_start_ns < after_ns) {
      if (++stale > options_.max_stale_frames)
        return {Code::kFault, "line-laser: " + std::to_string(stale) +
                                  " frames in a row exposed before the laser switched"};
      continue;
    }
    return Status::Ok();
  }
}

Status LineLaserScanner::Pair(CameraFrame& off, CameraFrame& on, Nanos& capture_ns) {
  ER_RETURN_IF_ERROR(laser_->Set(false).Prefixed("line-laser: laser"));
  capture_ns = clock_.Now();
  ER_RETURN_IF_ERROR(FreshFrame(capture_ns, off));
  ER_RETURN_IF_ERROR(laser_->Set(true).Prefixed("line-laser: laser"));
  const Nanos switched = clock_.Now();
  return FreshFrame(switched, on);
}

Status LineLaserScanner::Scan(RangeCapture& out) {
  if (!laser_) return {Code::kNotFound, "line-laser: no laser line"};
  ER_RETURN_IF_ERROR(options_.Check());
  ER_RETURN_IF_ERROR(camera_.Configure(options_.camera_settings).Prefixed("line-laser: camera"));
  ER_RETURN_IF_ERROR(camera_.Start().Prefixed("line-laser: camera start"));
  CameraFrame off, on;
  Nanos capture_ns = 0;
  Status s = Pair(off, on, capture_ns);
  // The laser goes off whatever happened.
  const Status laser_off = laser_->Set(false);
  const Status stop = camera_.Stop();
  ER_RETURN_IF_ERROR(s);
  ER_RETURN_IF_ERROR(laser_off.Prefixed("line-laser: laser off"));
  if (!stop.ok()) Log("laser")->warn("line-laser: camera stop: {}", stop.ToString());
  ER_RETURN_IF_ERROR(Triangulate(on, off, out.scan));
  out.capture_ns = capture_ns;
  out.exposure_us = on.exposure_us + off.exposure_us;
  return Status::Ok();
}

}  // namespace er::hal
