#include "firmware/preflight.h"

#include <sys/statvfs.h>

#include <cstdio>
#include <filesystem>

#include "hal/rig_devices.h"

namespace er {
namespace {

// A generous bound for one frame's wire header plus JSON tag.
constexpr std::uint64_t kMessageOverhead = 4096;
// A range scan as PLY: 16 bytes of x, y, z, intensity per point plus a grid list of one count
// byte and one index per cell (see common/range_scan.cpp), and the header.
constexpr std::uint64_t kRangeBytesPerCell = 21;
constexpr std::uint64_t kRangeHeader = 1024;

std::string Mb(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
  return buf;
}

// The camera fields a backend's Configure error may begin with (see hal/camera.h's backends).
std::string FieldOf(const std::string& message) {
  for (const char* f : {"pixel_format", "width, height", "exposure_us", "gain", "white_balance",
                        "device"})
    if (message.rfind(std::string(f) + ":", 0) == 0) return f;
  return "";
}

hal::CameraSettings SettingsFrom(const CameraConfig& c) {
  hal::CameraSettings s;
  s.width = c.width;
  s.height = c.height;
  s.pixel_format = c.pixel_format;
  s.exposure_us = c.exposure_us;
  s.gain = c.gain;
  for (std::size_t i = 0; i < 3 && i < c.white_balance.size(); ++i) s.white_balance[i] = c.white_balance[i];
  return s;
}

// Configures the camera as the config says. When it refuses without naming the field, tries
// the other pixel formats to tell whether the format is what it refuses.
PreflightCheck CheckCameraFormat(hal::Camera& camera, const CameraConfig& c) {
  PreflightCheck check{"camera format", false, ""};
  const hal::CameraSettings want = SettingsFrom(c);
  Status s = camera.Configure(want);
  const std::string mode = std::to_string(c.width) + "x" + std::to_string(c.height) + " " + c.pixel_format;
  if (s.ok()) {
    check.ok = true;
    check.detail = camera.Name() + " takes " + mode;
    return check;
  }
  std::string field = FieldOf(s.message());
  std::string extra;
  if (field.empty()) {
    std::string accepted;
    for (const char* f : {"RGB24", "BGR24", "YUYV", "MJPG"}) {
      if (f == c.pixel_format) continue;
      hal::CameraSettings other = want;
      other.pixel_format = f;
      if (camera.Configure(other).ok()) accepted += (accepted.empty() ? "" : ", ") + std::string(f);
    }
    field = accepted.empty() ? "pixel_format, width, height" : "pixel_format";
    if (!accepted.empty()) extra = "; at " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                                   " it takes " + accepted;
  }
  check.detail = "$.camera." + field + ": " + camera.Name() + " refuses " + mode + ": " +
                 s.message() + extra;
  return check;
}

PreflightCheck CheckCameraFrame(hal::Camera& camera, const CameraConfig& c) {
  PreflightCheck check{"camera frame", false, ""};
  Status s = camera.Start();
  hal::CameraFrame f;
  if (s.ok()) s = camera.Capture(f, Ms(c.timeout_ms));
  Status stop = camera.Stop();
  if (s.ok()) s = stop;
  if (!s.ok()) {
    check.detail = (s.code() == Code::kTimeout ? "$.camera.timeout_ms: " : "$.camera: ") + s.ToString();
    return check;
  }
  const std::size_t expected = static_cast<std::size_t>(f.width) * f.height * 3;
  if (f.width != c.width || f.height != c.height || f.data.size() != expected) {
    check.detail = "$.camera.width, height: a " + std::to_string(f.width) + "x" +
                   std::to_string(f.height) + " frame of " + std::to_string(f.data.size()) + " bytes";
    return check;
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "%dx%d %s, exposure %.0f us, gain %.2f", f.width, f.height,
                f.pixel_format.c_str(), f.exposure_us, f.gain);
  check.ok = true;
  check.detail = buf;
  return check;
}

// What an opened device is, for its "ok" line.
std::string Describe(const RigConfig& c, const hal::DeviceProbe& p, const hal::RigDevices& d) {
  const std::string lines = "$.lines.";
  if (p.where.rfind(lines, 0) == 0) {
    const LineConfig& l = c.lines.at(p.where.substr(lines.size()));
    return l.backend + " " + l.chip + ":" +
           (l.line_name.empty() ? std::to_string(l.offset) : l.line_name) + " " + l.direction;
  }
  if (p.where == "$.turntable")
    return c.turntable.backend + (c.turntable.backend == "grbl" ? " on " + c.turntable.port : "");
  if (p.where == "$.camera" && d.camera) return d.camera->Name();
  if (p.where == "$.range_scanner") return c.range_scanner.backend;
  if (p.where == "$.button") return "line " + c.button.line;
  if (p.where == "$.status_led_line") return "line " + c.status_led_line;
  for (const LightConfig& l : c.lights)
    if (p.device == "light " + std::to_string(l.id)) return "line " + l.line;
  return p.where;
}

}  // namespace

Status PreflightOptions::Check() const {
  if (!(spool_margin >= 1)) return {Code::kInvalidArgument, "spool_margin: expected >= 1"};
  if (profile.empty()) return {Code::kInvalidArgument, "profile: empty"};
  return Status::Ok();
}

ScanSize EstimateScanSize(const RigConfig& config, const ProfileConfig& profile) {
  ScanSize size;
  const RangeScannerConfig& rs = config.range_scanner;
  const std::uint64_t colour = static_cast<std::uint64_t>(config.camera.width) *
                                   static_cast<std::uint64_t>(config.camera.height) * 3 +
                               kMessageOverhead;
  // A range stop: a line-laser scanner gives one profile per laser (an entry per image row, or
  // column, and peak), a range finder one grid.
  const bool line_laser = rs.backend == "line-laser";
  const std::uint64_t range_frames = line_laser ? rs.lasers.size() : 1;
  const std::uint64_t range_cells =
      line_laser ? static_cast<std::uint64_t>(rs.stripe == "horizontal" ? config.camera.width : config.camera.height) *
                       static_cast<std::uint64_t>(rs.peaks_per_line)
                 : static_cast<std::uint64_t>(rs.rows) * static_cast<std::uint64_t>(rs.cols);
  const std::uint64_t range = range_cells * kRangeBytesPerCell + kRangeHeader + kMessageOverhead;
  for (const PassConfig& p : profile.passes) {
    const std::uint64_t stops = static_cast<std::uint64_t>(p.count);
    const std::uint64_t lights = std::max<std::size_t>(1, p.lights.size());
    if (p.pass == "range") {
      size.frames += stops * range_frames;
      size.bytes += stops * range_frames * range;
    } else if (p.pass == "calibration" && p.subject == Subject::kWhiteCard) {
      const std::uint64_t n = stops * lights * p.exposures.size();
      size.frames += n;
      size.bytes += n * colour;
    } else if (p.pass == "calibration" && p.subject == Subject::kBoard) {
      // Per board tilt and stop: a frame under each light, and one per laser (under the first).
      const std::uint64_t lasers = rs.lasers.size();
      const std::uint64_t n = stops * static_cast<std::uint64_t>(std::max(1, p.board_tilts)) * (lights + lasers);
      size.frames += n;
      size.bytes += n * colour;
    } else {
      size.frames += stops * lights;
      size.bytes += stops * lights * colour;
    }
  }
  size.bytes += 2 * kMessageOverhead;  // session start and end
  return size;
}

PreflightCheck CheckSpoolRoom(const RigConfig& config, const PreflightOptions& options,
                              std::uint64_t free_bytes, const std::string& where) {
  PreflightCheck check{"spool", false, ""};
  auto it = config.profiles.find(options.profile);
  if (it == config.profiles.end()) {
    check.detail = "$.profiles: no profile '" + options.profile + "'";
    return check;
  }
  const ScanSize size = EstimateScanSize(config, it->second);
  const double need = static_cast<double>(size.bytes) * options.spool_margin +
                      static_cast<double>(options.spool_reserve_bytes);
  char margin[16];
  std::snprintf(margin, sizeof margin, "%.2f", options.spool_margin);
  const std::string sum = "profile '" + options.profile + "': " + std::to_string(size.frames) +
                          " frames, " + Mb(static_cast<double>(size.bytes)) + " x " + margin +
                          " + " + Mb(static_cast<double>(options.spool_reserve_bytes)) +
                          " reserve = " + Mb(need) + "; " + Mb(static_cast<double>(free_bytes)) +
                          " free at " + where;
  check.ok = static_cast<double>(free_bytes) >= need;
  check.detail = check.ok ? sum : "$.uplink.spool_dir: too little room for the scan: " + sum;
  return check;
}

Status FreeBytesAt(const std::string& dir, std::uint64_t& free_bytes, std::string& measured_at) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec);
  if (ec) return {Code::kInvalidArgument, dir + ": " + ec.message()};
  while (!fs::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  struct statvfs v {};
  if (statvfs(p.c_str(), &v) != 0) return {Code::kIo, "statvfs " + p.string() + " failed"};
  free_bytes = static_cast<std::uint64_t>(v.f_bavail) * v.f_frsize;
  measured_at = p.string();
  return Status::Ok();
}

std::vector<PreflightCheck> RunPreflight(const RigConfig& config, const PreflightOptions& options,
                                         Clock& clock) {
  std::vector<PreflightCheck> checks;
  hal::RigDevices devices;
  for (const hal::DeviceProbe& p : hal::ProbeRigDevices(config, clock, devices))
    checks.push_back({p.device, p.status.ok(),
                      p.status.ok() ? Describe(config, p, devices) : p.status.ToString()});
  if (devices.camera) {
    checks.push_back(CheckCameraFormat(*devices.camera, config.camera));
    if (checks.back().ok && options.test_frame)
      checks.push_back(CheckCameraFrame(*devices.camera, config.camera));
  }
  std::uint64_t free_bytes = 0;
  std::string where;
  Status s = FreeBytesAt(config.uplink.spool_dir, free_bytes, where);
  if (s.ok()) checks.push_back(CheckSpoolRoom(config, options, free_bytes, where));
  else checks.push_back({"spool", false, "$.uplink.spool_dir: " + s.message()});
  return checks;
}

int PrintPreflight(const std::vector<PreflightCheck>& checks, std::ostream& out) {
  int failed = 0;
  for (const PreflightCheck& c : checks) {
    out << (c.ok ? "ok    " : "FAIL  ") << c.name << ": " << c.detail << "\n";
    if (!c.ok) ++failed;
  }
  out << "preflight: " << (failed ? std::to_string(failed) + " of " + std::to_string(checks.size()) +
                                        " checks failed"
                                  : "all " + std::to_string(checks.size()) + " checks passed")
      << "\n";
  return failed ? 1 : 0;
}

}  // namespace er
