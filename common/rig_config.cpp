#include "common/rig_config.h"

#include "common/stripe_peak.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "common/json_reader.h"
#include "common/srgb.h"

namespace er {
namespace {

void ReadPose(JsonReader& r, const std::string& key, Pose3& out, Problems& p, bool required) {
  const nlohmann::json* v = r.Raw(key, required);
  if (!v) return;
  Status s = PoseFromJson(*v, out, r.PathOf(key));
  if (!s.ok()) p.items.push_back(s.message());
}

void ReadIntrinsics(JsonReader& r, Intrinsics& k) {
  k.width = static_cast<int>(r.Integer("width", k.width, 1, 1 << 16, true));
  k.height = static_cast<int>(r.Integer("height", k.height, 1, 1 << 16, true));
  k.fx = r.Number("fx", k.fx, 1e-6, 1e7, true);
  k.fy = r.Number("fy", k.fy, 1e-6, 1e7, true);
  k.cx = r.Number("cx", k.cx, -1e6, 1e6, true);
  k.cy = r.Number("cy", k.cy, -1e6, 1e6, true);
  // OpenCV's [k1, k2, p1, p2, k3]; absent: a lens without distortion.
  const std::vector<double> d = r.Numbers("distortion", {k.k1, k.k2, k.p1, k.p2, k.k3}, 5);
  if (d.size() == 5) {
    for (double c : d)
      if (std::abs(c) > 100) r.Fail("distortion", "coefficients must lie in [-100, 100]");
    k.k1 = d[0], k.k2 = d[1], k.p1 = d[2], k.p2 = d[3], k.k3 = d[4];
  }
}

void ReadLine(JsonReader& r, LineConfig& l) {
  l.backend = r.Enum("backend", l.backend, {"sim", "gpiod"});
  l.chip = r.String("chip", l.chip);
  l.offset = static_cast<int>(r.Integer("offset", l.offset, -1, 4095));
  l.line_name = r.String("line_name", l.line_name);
  l.direction = r.Enum("direction", l.direction, {"output", "input"}, true);
  l.active_low = r.Bool("active_low", l.active_low);
  l.bias = r.Enum("bias", l.bias, {"as-is", "pull-up", "pull-down", "disable"});
  if (l.offset < 0 && l.line_name.empty())
    r.Fail("offset", "give the line's offset or its line_name");
}

void ReadTurntable(JsonReader& r, TurntableConfig& t) {
  t.backend = r.Enum("backend", t.backend, {"stepper", "grbl"}, true);
  t.step_line = r.String("step_line", t.step_line);
  t.dir_line = r.String("dir_line", t.dir_line);
  t.enable_line = r.String("enable_line", t.enable_line);
  t.index_line = r.String("index_line", t.index_line);
  t.steps_per_rev = static_cast<int>(r.Integer("steps_per_rev", t.steps_per_rev, 1, 100000));
  t.microsteps = static_cast<int>(r.Integer("microsteps", t.microsteps, 1, 256));
  t.gear_ratio = r.Number("gear_ratio", t.gear_ratio, 1e-3, 1e4);
  t.max_speed_dps = r.Number("max_speed_dps", t.max_speed_dps, 1e-3, 3600);
  t.accel_dps2 = r.Number("accel_dps2", t.accel_dps2, 1e-3, 1e5);
  t.pulse_us = r.Number("pulse_us", t.pulse_us, 1, 1e4);
  t.port = r.String("port", t.port);
  t.baud = static_cast<int>(r.Integer("baud", t.baud, 1200, 4000000));
  t.axis = r.Enum("axis", t.axis, {"X", "Y", "Z", "A", "B", "C"});
  t.units_per_degree = r.Number("units_per_degree", t.units_per_degree, 1e-9, 1e9);
  t.homing = r.Bool("homing", t.homing);
  t.settle_ms = r.Number("settle_ms", t.settle_ms, 0, 60000);
  t.timeout_ms = r.Number("timeout_ms", t.timeout_ms, 1, 3.6e6);
  t.index_tolerance_deg = r.Number("index_tolerance_deg", t.index_tolerance_deg, 1e-6, 10);
  r.Object("grbl", [&](JsonReader& gr) {
    t.grbl.reply_timeout_ms = gr.Number("reply_timeout_ms", t.grbl.reply_timeout_ms, 1, 600000);
    t.grbl.retries = static_cast<int>(gr.Integer("retries", t.grbl.retries, 0, 100));
    t.grbl.poll_ms = gr.Number("poll_ms", t.grbl.poll_ms, 1, 60000);
  });
}

void ReadCamera(JsonReader& r, CameraConfig& c) {
  c.backend = r.Enum("backend", c.backend, {"sim", "v4l2", "libcamera"}, true);
  c.device = r.String("device", c.device);
  c.width = static_cast<int>(r.Integer("width", c.width, 16, 16384));
  c.height = static_cast<int>(r.Integer("height", c.height, 16, 16384));
  c.pixel_format = r.Enum("pixel_format", c.pixel_format, {"RGB24", "YUYV", "MJPG", "BGR24"});
  c.exposure_us = r.Number("exposure_us", c.exposure_us, 1, 1e7);
  c.gain = r.Number("gain", c.gain, 0.01, 1000);
  c.white_balance = r.Numbers("white_balance", c.white_balance, 3);
  for (double g : c.white_balance)
    if (g <= 0) r.Fail("white_balance", "gains must be positive");
  c.timeout_ms = r.Number("timeout_ms", c.timeout_ms, 1, 600000);
  c.buffers = static_cast<int>(r.Integer("buffers", c.buffers, 2, 32));
  c.strict_controls = r.Bool("strict_controls", c.strict_controls);
  if (c.backend != "sim" && c.device.empty()) r.Fail("device", "required for backend " + c.backend);
}

void ReadScanner(JsonReader& r, RangeScannerConfig& s) {
  s.backend = r.Enum("backend", s.backend, {"sim", "line-laser"}, true);
  s.rows = static_cast<int>(r.Integer("rows", s.rows, 1, 8192));
  s.cols = static_cast<int>(r.Integer("cols", s.cols, 1, 8192));
  const nlohmann::json* lasers = r.Raw("lasers");
  if (lasers) {
    bool ok = lasers->is_array() && !lasers->empty();
    if (ok)
      for (const auto& e : *lasers) ok = ok && e.is_string() && !e.get<std::string>().empty();
    if (!ok) r.Fail("lasers", "expected a non-empty array of line names");
    else s.lasers = lasers->get<std::vector<std::string>>();
    std::set<std::string> seen;
    for (const std::string& l : s.lasers)
      if (!seen.insert(l).second) r.Fail("lasers", "line \"" + l + "\" appears twice");
  }
  s.stripe = r.Enum("stripe", s.stripe, {"vertical", "horizontal"});
  s.peak_threshold = r.Number("peak_threshold", s.peak_threshold, 1, 255);
  s.peak_window = static_cast<int>(r.Integer("peak_window", s.peak_window, 1, 64));
  s.peaks_per_line = static_cast<int>(r.Integer("peaks_per_line", s.peaks_per_line, 1, kMaxStripePeaks));
}

void ReadSim(JsonReader& r, SimConfig& s, Problems& p) {
  s.object = r.String("object", s.object);
  s.texture = r.String("texture", s.texture);
  s.object_scale = r.Number("object_scale", s.object_scale, 1e-6, 1e6);
  s.object_offset_mm = r.Numbers("object_offset_mm", s.object_offset_mm, 2);
  r.ObjectArray("lights", [&](JsonReader& lr, std::size_t) {
    SimConfig::Light l;
    l.id = static_cast<int>(lr.Integer("id", l.id, 0, 63, true));
    l.position_table = lr.Numbers("position_table", l.position_table, 3, true);
    l.intensity = lr.Number("intensity", l.intensity, 0, 100);
    s.lights.push_back(l);
  });
  r.ObjectArray("lasers", [&](JsonReader& lr, std::size_t) {
    SimConfig::Laser l;
    l.line = lr.String("line", l.line, true);
    l.origin_table = lr.Numbers("origin_table", l.origin_table, 3, true);
    l.plane_table = lr.Numbers("plane_table", l.plane_table, 4, true);
    l.power = lr.Number("power", l.power, 0, 1000);
    l.width_mm = lr.Number("width_mm", l.width_mm, 0.01, 100);
    l.colour = lr.Numbers("colour", l.colour, 3);
    for (double c : l.colour)
      if (c < 0) lr.Fail("colour", "components must not be negative");
    if (l.plane_table.size() == 4 && l.origin_table.size() == 3) {
      const Vec3 n(l.plane_table[0], l.plane_table[1], l.plane_table[2]);
      const Vec3 o(l.origin_table[0], l.origin_table[1], l.origin_table[2]);
      if (n.norm() < 1e-9) lr.Fail("plane_table", "the plane normal [nx, ny, nz] must not be zero");
      else if (std::fabs(n.dot(o) + l.plane_table[3]) / n.norm() > 1e-3)
        lr.Fail("plane_table", "must contain origin_table (within 1 mm): a laser fans its plane from its origin");
      if (o.z() <= 0) lr.Fail("origin_table", "must lie above the table top (z > 0)");
    }
    s.lasers.push_back(l);
  });
  r.Object("table", [&](JsonReader& tr) {
    s.table.radius_m = tr.Number("radius_m", s.table.radius_m, 0, 10);
    s.table.albedo = tr.Number("albedo", s.table.albedo, 0, 1);
    s.table.lit = tr.Bool("lit", s.table.lit);
  });
  if (r.Has("board")) {
    SimConfig::Board b;
    r.Object("board", [&](JsonReader& br) {
      b.file = br.String("file", b.file);
      const nlohmann::json* spec = br.Raw("spec");
      if (spec) b.spec = *spec;
      if (b.file.empty() == !spec) br.Fail("file", "give the board's file or its inline spec (one of them)");
      b.tilts_deg = br.Numbers("tilts_deg", b.tilts_deg);
      if (b.tilts_deg.empty()) br.Fail("tilts_deg", "needs at least one tilt");
      for (double t : b.tilts_deg)
        if (!(t >= 0 && t <= 80)) br.Fail("tilts_deg", "tilts lie in [0, 80] degrees back from upright");
      b.margin_mm = br.Number("margin_mm", b.margin_mm, 0, 1000);
      b.press_after_s = br.Number("press_after_s", b.press_after_s, 0, 3600);
    });
    s.board = b;
  }
  if (const nlohmann::json* person = r.Raw("person")) {
    bool ok = person->is_array();
    for (const auto& e : ok ? *person : nlohmann::json::array()) {
      Subject subject = Subject::kNone;
      ok = ok && e.is_string() && ParseSubject(e.get<std::string>(), subject) && subject != Subject::kNone;
      if (ok) s.person.push_back(subject);
    }
    if (!ok) r.Fail("person", "expected an array of \"board\", \"white-card\" or \"backdrop\"");
  }
  r.Object("photometry", [&](JsonReader& pr) { ReadSimPhotometry(pr, s.photometry); });
  s.ambient = r.Number("ambient", s.ambient, 0, 1);
  s.specular = r.Number("specular", s.specular, 0, 10);
  s.shininess = r.Number("shininess", s.shininess, 1, 10000);
  s.camera_noise_sigma = r.Number("camera_noise_sigma", s.camera_noise_sigma, 0, 50);
  s.supersample = static_cast<int>(r.Integer("supersample", s.supersample, 1, 8));
  s.range_noise_m = r.Number("range_noise_m", s.range_noise_m, 0, 0.1);
  s.miss_step_every = static_cast<int>(r.Integer("miss_step_every", s.miss_step_every, 0, 1 << 30));
  r.ObjectArray("button_presses", [&](JsonReader& br, std::size_t) {
    SimConfig::ButtonPress b;
    b.at_s = br.Number("at_s", b.at_s, 0, 1e6, true);
    b.hold_s = br.Number("hold_s", b.hold_s, 0.001, 3600);
    s.button_presses.push_back(b);
  });
  s.backlash_deg = r.Number("backlash_deg", s.backlash_deg, 0, 10);
  s.eccentricity_deg = r.Number("eccentricity_deg", s.eccentricity_deg, 0, 10);
  if (r.Has("true_camera")) {
    Intrinsics k;
    r.Object("true_camera", [&](JsonReader& kr) { ReadIntrinsics(kr, k); });
    s.true_camera = k;
  }
  if (r.Has("true_cam_from_table")) {
    Pose3 pose;
    ReadPose(r, "true_cam_from_table", pose, p, false);
    s.true_cam_from_table = pose;
  }
  if (r.Has("true_scanner_from_table")) {
    Pose3 pose;
    ReadPose(r, "true_scanner_from_table", pose, p, false);
    s.true_scanner_from_table = pose;
  }
  s.seed = static_cast<std::uint64_t>(r.Integer("seed", static_cast<long long>(s.seed), 0));
}

void ReadPass(JsonReader& r, PassConfig& pc) {
  pc.pass = r.Enum("pass", pc.pass, {"range", "colour", "calibration"}, true);
  pc.count = static_cast<int>(r.Integer("count", pc.count, 1, 100000, true));
  pc.step_deg = r.Number("step_deg", pc.step_deg, -360, 360, true);
  pc.start_deg = r.Number("start_deg", pc.start_deg, -360, 360);
  const nlohmann::json* lights = r.Raw("lights");
  if (lights) {
    bool ok = lights->is_array() && !lights->empty();
    if (ok)
      for (const auto& e : *lights) ok = ok && e.is_number_integer() && e.get<int>() >= 0;
    if (!ok) r.Fail("lights", "expected a non-empty array of light ids (integers >= 0)");
    else pc.lights = lights->get<std::vector<int>>();
  }
  pc.board_tilts = static_cast<int>(r.Integer("board_tilts", pc.board_tilts, 0, 100));
  if (pc.pass != "calibration" && pc.board_tilts > 0) r.Fail("board_tilts", "only a calibration pass changes the board");
  if (pc.pass == "calibration") {
    const std::string subject = r.Enum("subject", "board", {"board", "white-card", "backdrop"});
    ParseSubject(subject, pc.subject);
    if (pc.subject != Subject::kBoard && pc.board_tilts > 0)
      r.Fail("board_tilts", "only a pass of the board changes its tilt");
  }
  if (r.Has("exposures")) {
    pc.exposures = r.Numbers("exposures", {});
    if (pc.pass != "calibration" || pc.subject != Subject::kWhiteCard)
      r.Fail("exposures", "only a white-card calibration pass brackets its exposure");
    if (pc.exposures.empty()) r.Fail("exposures", "needs at least one exposure");
    for (double e : pc.exposures)
      if (!(e > 0 && e <= 100)) r.Fail("exposures", "factors of camera.exposure_us lie in (0, 100]");
  }
  if (pc.pass == "range") pc.lights.clear();
}

// The lasers: a line-laser scanner needs a calibrated plane for each of its lasers; the
// simulator's lasers switch on lines of $.lines.
template <class Need>
void CrossCheckLasers(const RigConfig& c, Problems& p, const Need& need) {
  const std::vector<std::string>& lasers = c.range_scanner.lasers;
  for (std::size_t i = 0; i < c.calibration.lasers.size(); ++i) {
    const std::string& line = c.calibration.lasers[i].line;
    const std::string where = "$.calibration.lasers[" + std::to_string(i) + "].line";
    if (std::find(lasers.begin(), lasers.end(), line) == lasers.end())
      p.Add(where, "laser \"" + line + "\" is not in $.range_scanner.lasers");
    for (std::size_t k = 0; k < i; ++k)
      if (c.calibration.lasers[k].line == line) p.Add(where, "laser \"" + line + "\" appears twice");
  }
  if (c.range_scanner.backend == "line-laser")
    for (std::size_t i = 0; i < lasers.size(); ++i)
      if (!c.calibration.FindLaser(lasers[i]))
        p.Add("$.calibration.lasers", "needs the plane_cam of laser \"" + lasers[i] +
                                          "\" ($.range_scanner.lasers[" + std::to_string(i) +
                                          "]) for range_scanner.backend \"line-laser\"");
  for (std::size_t i = 0; i < c.sim.lasers.size(); ++i) {
    const std::string where = "$.sim.lasers[" + std::to_string(i) + "].line";
    need(where, c.sim.lasers[i].line, "output");
    for (std::size_t k = 0; k < i; ++k)
      if (c.sim.lasers[k].line == c.sim.lasers[i].line)
        p.Add(where, "laser \"" + c.sim.lasers[i].line + "\" appears twice");
  }
}

// Checks across sections: every line a device names must exist with the right direction.
void CrossCheck(const RigConfig& c, Problems& p) {
  auto need = [&](const std::string& where, const std::string& line, const char* dir) {
    if (line.empty()) return;
    auto it = c.lines.find(line);
    if (it == c.lines.end()) {
      p.Add(where, "names line \"" + line + "\", which is not in $.lines");
    } else if (it->second.direction != dir) {
      p.Add(where, "line \"" + line + "\" must be an " + dir + " (it is an " +
                       it->second.direction + ")");
    }
  };
  if (c.turntable.backend == "stepper") {
    need("$.turntable.step_line", c.turntable.step_line, "output");
    need("$.turntable.dir_line", c.turntable.dir_line, "output");
    need("$.turntable.enable_line", c.turntable.enable_line, "output");
    need("$.turntable.index_line", c.turntable.index_line, "input");
  }
  for (std::size_t i = 0; i < c.range_scanner.lasers.size(); ++i)
    need("$.range_scanner.lasers[" + std::to_string(i) + "]", c.range_scanner.lasers[i], "output");
  CrossCheckLasers(c, p, need);
  std::set<int> ids;
  for (std::size_t i = 0; i < c.lights.size(); ++i) {
    const std::string where = "$.lights[" + std::to_string(i) + "]";
    need(where + ".line", c.lights[i].line, "output");
    if (!ids.insert(c.lights[i].id).second)
      p.Add(where + ".id", "light id " + std::to_string(c.lights[i].id) + " appears twice");
  }
  std::set<int> calibrated;
  for (std::size_t i = 0; i < c.calibration.lights.size(); ++i) {
    const std::string where = "$.calibration.lights[" + std::to_string(i) + "].id";
    const int id = c.calibration.lights[i].id;
    if (!ids.count(id)) p.Add(where, "light id " + std::to_string(id) + " is not in $.lights");
    if (!calibrated.insert(id).second) p.Add(where, "light id " + std::to_string(id) + " appears twice");
  }
  need("$.button.line", c.button.line, "input");
  need("$.button.led_line", c.button.led_line, "output");
  for (const auto& [name, prof] : c.profiles)
    for (std::size_t i = 0; i < prof.passes.size(); ++i)
      if (prof.passes[i].board_tilts > 0 && c.button.line.empty())
        p.Add("$.profiles." + name + ".passes[" + std::to_string(i) + "].board_tilts",
              "the rig waits for the button before each tilt: needs $.button.line");
  need("$.status_led_line", c.status_led_line, "output");
  for (const auto& [name, prof] : c.profiles) {
    for (std::size_t i = 0; i < prof.passes.size(); ++i) {
      for (int id : prof.passes[i].lights) {
        if (!ids.count(id))
          p.Add("$.profiles." + name + ".passes[" + std::to_string(i) + "].lights",
                "light id " + std::to_string(id) + " is not in $.lights");
      }
    }
  }
  if (!c.profiles.count("default")) p.Add("$.profiles", "needs a \"default\" profile");
  if (c.calibration.camera.width != c.camera.width ||
      c.calibration.camera.height != c.camera.height)
    p.Add("$.calibration.camera", "size differs from $.camera width/height");
}

// The calibration section, inline or from its own file (etex calibrate's output, whose
// residuals and provenance are kept as written).
void ReadCalibration(JsonReader& r, CalibrationConfig& cal, Problems& p) {
  r.Object("camera", [&](JsonReader& cr) {
    cr.Object("intrinsics", [&](JsonReader& kr) { ReadIntrinsics(kr, cal.camera); }, true);
    ReadPose(cr, "cam_from_table", cal.cam_from_table, p, true);
  }, true);
  r.Object("scanner", [&](JsonReader& sr) {
    sr.Object("intrinsics", [&](JsonReader& kr) { ReadIntrinsics(kr, cal.scanner); }, true);
    ReadPose(sr, "scanner_from_table", cal.scanner_from_table, p, true);
  }, true);
  r.ObjectArray("lasers", [&](JsonReader& lr, std::size_t) {
    CalibrationConfig::Laser l;
    l.line = lr.String("line", l.line, true);
    l.plane_cam = lr.Numbers("plane_cam", l.plane_cam, 4, true);
    const std::vector<double>& n = l.plane_cam;
    if (n.size() == 4 && n[0] * n[0] + n[1] * n[1] + n[2] * n[2] < 1e-12)
      lr.Fail("plane_cam", "the plane normal [nx, ny, nz] must not be zero");
    cal.lasers.push_back(l);
  });
  r.ObjectArray("lights", [&](JsonReader& lr, std::size_t) {
    CalibrationConfig::Light l;
    l.id = static_cast<int>(lr.Integer("id", l.id, 0, 63, true));
    const std::vector<double> pos = lr.Numbers("position_table", {}, 3, true);
    if (pos.size() == 3) l.position_table = Vec3(pos[0], pos[1], pos[2]);
    // A light farther than this is no point light of a turntable rig: a unit slip (mm?).
    if (l.position_table.norm() > 100) lr.Fail("position_table", "is more than 100 m from the table (metres expected)");
    cal.lights.push_back(l);
  });
  r.Object("photometry", [&](JsonReader& pr) { ReadPhotometry(pr, cal.photometry); });
  for (const char* key : {"residuals", "provenance"})
    if (const nlohmann::json* v = r.Raw(key); v && !v->is_object()) r.Fail(key, "expected an object");
}

// $.calibration as a file name: relative to the rig-config's folder. Problems inside the file
// are reported at $.calibration with the file's name and their path in the file. Returns the
// file's JSON (null when it could not be read).
nlohmann::json ReadCalibrationFile(const std::string& name, const std::string& source_name, CalibrationConfig& cal,
                                   Problems& p) {
  std::filesystem::path file(name);
  if (file.is_relative()) file = std::filesystem::path(source_name).parent_path() / file;
  nlohmann::json j;
  if (Status s = ReadJsonFile(file.string(), j); !s.ok()) {
    p.Add("$.calibration", s.message());
    return nullptr;
  }
  Problems inner;
  JsonReader r(j, "$", inner);
  ReadCalibration(r, cal, inner);
  r.Finish();
  for (const std::string& item : inner.items) p.Add("$.calibration", file.string() + ": " + item);
  return j;
}

}  // namespace

void ReadSimPhotometry(JsonReader& pr, SimConfig::CameraPhotometry& ph) {
  ph.vignetting = pr.Numbers("vignetting", ph.vignetting, 3);
  ph.colour_gains = pr.Numbers("colour_gains", ph.colour_gains, 3);
  for (double g : ph.colour_gains)
    if (!(g > 0)) pr.Fail("colour_gains", "gains must be positive");
  const std::string response = pr.Enum("response", "srgb", {"srgb", "filmic"});
  ph.response = response == "filmic" ? SimConfig::CameraPhotometry::Response::kFilmic
                                     : SimConfig::CameraPhotometry::Response::kSrgb;
  ph.gamma = pr.Number("gamma", ph.gamma, 1, 4);
  ph.shoulder = pr.Number("shoulder", ph.shoulder, 0.05, 100);
}

double SimConfig::CameraPhotometry::Encode(double linear) const {
  linear = std::clamp(linear, 0.0, 1.0);
  if (response == Response::kSrgb) return LinearToSrgb255(static_cast<float>(linear)) / 255.0;
  const double y = std::pow(linear, 1.0 / gamma);
  return (1 + shoulder) * y / (y + shoulder);
}

const CalibrationConfig::Laser* CalibrationConfig::FindLaser(const std::string& line) const {
  for (const Laser& l : lasers)
    if (l.line == line) return &l;
  return nullptr;
}

nlohmann::json CalibrationConfig::ToJson() const {
  nlohmann::json j = {{"camera", {{"intrinsics", IntrinsicsToJson(camera)},
                                  {"cam_from_table", PoseToJson(cam_from_table)}}},
                      {"scanner", {{"intrinsics", IntrinsicsToJson(scanner)},
                                   {"scanner_from_table", PoseToJson(scanner_from_table)}}}};
  for (const Laser& l : lasers) j["lasers"].push_back({{"line", l.line}, {"plane_cam", l.plane_cam}});
  for (const Light& l : lights)
    j["lights"].push_back({{"id", l.id}, {"position_table", {l.position_table.x(), l.position_table.y(), l.position_table.z()}}});
  if (!photometry.IsIdentity()) j["photometry"] = PhotometryToJson(photometry);
  return j;
}

Status ParseRigConfig(const nlohmann::json& j, RigConfig& out, const std::string& source_name) {
  Problems p;
  RigConfig c;
  JsonReader root(j, "$", p);
  c.name = root.String("name", c.name);
  root.ObjectMap("lines", [&](const std::string& name, JsonReader& r) {
    LineConfig l;
    ReadLine(r, l);
    c.lines[name] = l;
  });
  root.Object("turntable", [&](JsonReader& r) { ReadTurntable(r, c.turntable); }, true);
  root.Object("camera", [&](JsonReader& r) { ReadCamera(r, c.camera); }, true);
  root.Object("range_scanner", [&](JsonReader& r) { ReadScanner(r, c.range_scanner); });
  root.ObjectArray("lights", [&](JsonReader& r, std::size_t) {
    LightConfig l;
    l.id = static_cast<int>(r.Integer("id", 0, 0, 63, true));
    l.line = r.String("line", "", true);
    c.lights.push_back(l);
  });
  root.Object("button", [&](JsonReader& r) {
    c.button.line = r.String("line", c.button.line);
    c.button.led_line = r.String("led_line", c.button.led_line);
    c.button.debounce_ms = r.Number("debounce_ms", c.button.debounce_ms, 0, 1000);
    c.button.long_press_ms = r.Number("long_press_ms", c.button.long_press_ms, 1, 60000);
  });
  c.status_led_line = root.String("status_led_line", c.status_led_line);
  nlohmann::json calibration_file;
  if (j.contains("calibration") && j["calibration"].is_string()) {
    calibration_file = ReadCalibrationFile(j["calibration"].get<std::string>(), source_name, c.calibration, p);
    root.Raw("calibration");
  } else {
    root.Object("calibration", [&](JsonReader& r) { ReadCalibration(r, c.calibration, p); }, true);
  }
  root.ObjectMap("profiles", [&](const std::string& name, JsonReader& r) {
    ProfileConfig prof;
    r.ObjectArray("passes", [&](JsonReader& pr, std::size_t) {
      PassConfig pc;
      ReadPass(pr, pc);
      prof.passes.push_back(pc);
    }, true);
    c.profiles[name] = prof;
  }, true);
  root.Object("uplink", [&](JsonReader& r) {
    c.uplink.host = r.String("host", c.uplink.host);
    c.uplink.port = static_cast<int>(r.Integer("port", c.uplink.port, 1, 65535));
    c.uplink.spool_dir = r.String("spool_dir", c.uplink.spool_dir);
    c.uplink.window = static_cast<int>(r.Integer("window", c.uplink.window, 1, 4096));
    c.uplink.reconnect_ms = r.Number("reconnect_ms", c.uplink.reconnect_ms, 1, 600000);
    c.uplink.ack_timeout_ms = r.Number("ack_timeout_ms", c.uplink.ack_timeout_ms, 10, 3.6e6);
  });
  root.Object("sim", [&](JsonReader& r) { ReadSim(r, c.sim, p); });
  root.Finish();
  if (p.empty()) CrossCheck(c, p);
  if (c.range_scanner.rows != c.calibration.scanner.height ||
      c.range_scanner.cols != c.calibration.scanner.width) {
    if (p.empty())
      p.Add("$.calibration.scanner.intrinsics", "size differs from $.range_scanner rows/cols");
  }
  ER_RETURN_IF_ERROR(p.ToStatus(source_name));
  c.source = j;
  // The recorded rig-config stands alone: the file's calibration in place of its name.
  if (!calibration_file.is_null()) c.source["calibration"] = calibration_file;
  out = std::move(c);
  return Status::Ok();
}

Status LoadRigConfig(const std::string& path, RigConfig& out) {
  nlohmann::json j;
  ER_RETURN_IF_ERROR(ReadJsonFile(path, j));
  return ParseRigConfig(j, out, path);
}

}  // namespace er
