#include "hal/drivers/line_laser_scanner.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/log.h"
#include "common/stripe_peak.h"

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
  o.peaks_per_line = rs.peaks_per_line;
  for (const std::string& line : rs.lasers) {
    LaserPlane plane;
    plane.line = line;
    const CalibrationConfig::Laser* cal = config.calibration.FindLaser(line);
    if (cal && cal->plane_cam.size() == 4) {
      const std::vector<double>& p = cal->plane_cam;
      const Vec3 n(p[0], p[1], p[2]);
      const double len = n.norm();
      if (len > 0) {
        plane.normal_cam = n / len;
        plane.d = p[3] / len;
      }
    }
    o.lasers.push_back(plane);
  }
  o.camera = config.calibration.camera;
  o.scanner_from_cam =
      config.calibration.scanner_from_table * config.calibration.cam_from_table.inverse();
  const CameraConfig& cc = config.camera;
  o.max_stale_frames = StaleFrameLimit(cc.buffers);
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
  if (lasers.empty()) return {Code::kInvalidArgument, "line-laser: no laser"};
  for (const LaserPlane& l : lasers)
    if (std::fabs(l.normal_cam.norm() - 1.0) > 1e-6)
      return {Code::kInvalidArgument,
              "line-laser: laser " + l.line + ": the plane normal must be a unit vector"};
  if (!(peak_threshold > 0)) return {Code::kInvalidArgument, "line-laser: peak_threshold > 0"};
  if (peak_window < 1) return {Code::kInvalidArgument, "line-laser: peak_window >= 1"};
  if (peaks_per_line < 1 || peaks_per_line > kMaxStripePeaks)
    return {Code::kInvalidArgument, "line-laser: peaks_per_line in [1, " + std::to_string(kMaxStripePeaks) + "]"};
  if (frame_timeout_ns <= 0) return {Code::kInvalidArgument, "line-laser: frame timeout > 0"};
  return Status::Ok();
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
                                   std::vector<std::unique_ptr<DigitalOutput>> lasers,
                                   Clock& clock)
    : options_(options), camera_(camera), lasers_(std::move(lasers)), clock_(clock) {}

Status LineLaserScanner::Triangulate(int laser, const CameraFrame& on, const CameraFrame& off,
                                     RangeScan& out) const {
  if (laser < 0 || laser >= static_cast<int>(options_.lasers.size()))
    return {Code::kInvalidArgument, "line-laser: no laser " + std::to_string(laser)};
  const LaserPlane& plane = options_.lasers[laser];
  std::vector<float> diff;
  ER_RETURN_IF_ERROR(StripeDifference(on, off, diff));
  const Intrinsics k = options_.camera.Scaled(on.width, on.height);
  const int lines = options_.vertical_stripe ? on.height : on.width;
  const int n = options_.vertical_stripe ? on.width : on.height;
  const int stride = options_.vertical_stripe ? 1 : on.width;
  const int per_line = options_.peaks_per_line;
  out.Resize(lines, per_line);
  std::fill(out.valid.begin(), out.valid.end(), 0);
  std::fill(out.reflectance.begin(), out.reflectance.end(), 0.0f);
  for (Eigen::Vector3f& p : out.points) p.setZero();
  double pos[kMaxStripePeaks], peak[kMaxStripePeaks];
  for (int line = 0; line < lines; ++line) {
    const std::size_t first = options_.vertical_stripe
                                  ? static_cast<std::size_t>(line) * on.width
                                  : static_cast<std::size_t>(line);
    const int found = FindStripePeaks(diff.data() + first, n, stride, options_.peak_threshold,
                                      options_.peak_window, per_line, pos, peak);
    for (int i = 0; i < found; ++i) {
      // Pixel centres sit at index + 0.5 (common/geometry.h).
      const double u = options_.vertical_stripe ? pos[i] + 0.5 : line + 0.5;
      const double v = options_.vertical_stripe ? line + 0.5 : pos[i] + 0.5;
      Vec3 p_cam;
      if (!TriangulatePixel(k, plane.normal_cam, plane.d, u, v, p_cam)) continue;
      const std::size_t cell = static_cast<std::size_t>(line) * per_line + i;
      out.points[cell] = (options_.scanner_from_cam * p_cam).cast<float>();
      out.reflectance[cell] = static_cast<float>(std::clamp(peak[i] / 255.0, 0.0, 1.0));
      out.valid[cell] = 1;
    }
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

std::vector<std::string> LineLaserScanner::Lasers() const {
  std::vector<std::string> out;
  for (const LaserPlane& l : options_.lasers) out.push_back(l.line);
  return out;
}

Status LineLaserScanner::SetLaser(const std::string& line, bool on, Nanos& switched_ns) {
  for (std::size_t i = 0; i < lasers_.size(); ++i) {
    if (options_.lasers[i].line != line) continue;
    ER_RETURN_IF_ERROR(lasers_[i]->Set(on).Prefixed("line-laser: laser " + line));
    switched_ns = clock_.Now();
    return Status::Ok();
  }
  return {Code::kNotFound, "line-laser: no laser on line " + line};
}

Status LineLaserScanner::AllOff() {
  Status first;
  for (std::size_t i = 0; i < lasers_.size(); ++i) {
    Status s = lasers_[i]->Set(false);
    if (first.ok() && !s.ok()) first = s.Prefixed("line-laser: laser " + options_.lasers[i].line);
  }
  return first;
}

Status LineLaserScanner::FrameWith(int on, CameraFrame& frame, Nanos& switched_ns) {
  for (std::size_t i = 0; i < lasers_.size(); ++i)
    if (static_cast<int>(i) != on)
      ER_RETURN_IF_ERROR(lasers_[i]->Set(false).Prefixed("line-laser: laser " + options_.lasers[i].line));
  if (on >= 0)
    ER_RETURN_IF_ERROR(lasers_[on]->Set(true).Prefixed("line-laser: laser " + options_.lasers[on].line));
  switched_ns = clock_.Now();
  return FreshFrame(switched_ns, frame);
}

Status LineLaserScanner::Scan(std::vector<RangeCapture>& out) {
  ER_RETURN_IF_ERROR(options_.Check());
  if (lasers_.size() != options_.lasers.size())
    return {Code::kInvalidArgument, "line-laser: " + std::to_string(lasers_.size()) + " laser lines for " +
                                        std::to_string(options_.lasers.size()) + " calibrated lasers"};
  ER_RETURN_IF_ERROR(camera_.Configure(options_.camera_settings).Prefixed("line-laser: camera"));
  ER_RETURN_IF_ERROR(camera_.Start().Prefixed("line-laser: camera start"));
  CameraFrame off;
  std::vector<CameraFrame> on(lasers_.size());
  std::vector<Nanos> on_ns(lasers_.size(), 0);
  Nanos off_ns = 0;
  Status s = FrameWith(-1, off, off_ns);
  for (std::size_t i = 0; i < lasers_.size() && s.ok(); ++i)
    s = FrameWith(static_cast<int>(i), on[i], on_ns[i]);
  // The lasers go off whatever happened.
  const Status lasers_off = AllOff();
  const Status stop = camera_.Stop();
  ER_RETURN_IF_ERROR(s);
  ER_RETURN_IF_ERROR(lasers_off);
  if (!stop.ok()) Log("laser")->warn("line-laser: camera stop: {}", stop.ToString());
  out.assign(lasers_.size(), RangeCapture{});
  for (std::size_t i = 0; i < lasers_.size(); ++i) {
    ER_RETURN_IF_ERROR(Triangulate(static_cast<int>(i), on[i], off, out[i].scan));
    out[i].laser = options_.lasers[i].line;
    out[i].capture_ns = on[i].exposure_start_ns;
    out[i].exposure_us = on[i].exposure_us + off.exposure_us;
  }
  return Status::Ok();
}

}  // namespace er::hal
