#include "host/calibrate/calibrate_sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <tuple>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "host/calibrate/board_pose.h"
#include "host/calibrate/calibration_files.h"
#include "common/geometry.h"
#include "common/frame_photometry.h"
#include "common/log.h"
#include "host/calibrate/residual_picture.h"

namespace er {
namespace {

using StopKey = std::tuple<int, int>;  // board tilt, step index

template <typename... A>
std::string Fmt(const char* f, A... a) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a...);
  return buf;
}

std::string FrameName(const FrameTag& t) {
  return FrameFileName(t) + " (tilt " + std::to_string(t.board_tilt) + ", " + Fmt("%g", t.commanded_angle_deg) +
         " deg" + (t.laser.empty() ? "" : ", " + t.laser) + ")";
}

cv::Mat ReadFrame(const Dataset& d, const FrameTag& t, int flags) {
  const cv::Mat m = cv::imread(d.PathOf(t), flags);
  if (m.empty()) throw Error(d.PathOf(t) + ": not a readable image", Code::kIo);
  return m;
}

// A board frame as a flat, neutral sRGB camera would have taken it (common/frame_photometry.h):
// the corners' contrast no longer falls towards the image's corners or follows the camera's tone
// curve (which cost the small sweep 0.07 deg of its axis), and the board's shading is linear light.
cv::Mat ReadCorrectedFrame(const Dataset& d, const FrameTag& t, const Photometry& p) {
  const cv::Mat bgr = ReadFrame(d, t, cv::IMREAD_COLOR);
  if (p.IsIdentity()) return bgr;
  RgbImage img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  img.data.resize(static_cast<std::size_t>(img.width) * img.height * 3);
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, img.data.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ThrowIfError(CorrectFrame(p, img).Prefixed(d.PathOf(t)));
  cv::Mat out;
  cv::cvtColor(rgb, out, cv::COLOR_RGB2BGR);
  return out;
}

std::vector<std::string> LaserLines(const nlohmann::json& rig) {
  std::vector<std::string> lines;
  const nlohmann::json* rs = rig.contains("range_scanner") ? &rig["range_scanner"] : nullptr;
  if (rs && rs->contains("lasers") && (*rs)["lasers"].is_array())
    for (const auto& l : (*rs)["lasers"]) if (l.is_string()) lines.push_back(l.get<std::string>());
  return lines;
}

// The range scanner's grid for a line-laser rig: the camera's pinhole scaled to cols x rows.
Intrinsics ScannerGrid(const Intrinsics& camera, const nlohmann::json& rig) {
  int cols = camera.width, rows = camera.height;
  if (rig.contains("range_scanner")) {
    cols = rig["range_scanner"].value("cols", cols);
    rows = rig["range_scanner"].value("rows", rows);
  }
  return camera.Pinhole().Scaled(cols, rows);
}

// The stripe points and the fitted planes over one laser-off view (colour), for the picture.
cv::Mat StripePicture(const cv::Mat& off_bgr, const Intrinsics& k, const Pose3& cam_from_board, const BoardSpec& b,
                      const std::vector<LaserFit>& lasers) {
  cv::Mat pic = off_bgr.clone();
  const cv::Scalar colours[] = {{255, 0, 255}, {255, 255, 0}, {0, 165, 255}, {0, 255, 0}};
  const double w = b.squares_x * b.square_m(), h = b.squares_y * b.square_m();
  for (std::size_t l = 0; l < lasers.size(); ++l) {
    const cv::Scalar c = colours[l % 4];
    for (const Vec3& p : lasers[l].points) {
      const Eigen::Vector2d q = k.Project(p) - Eigen::Vector2d(0.5, 0.5);
      cv::circle(pic, cv::Point2d(q.x(), q.y()), 0, c, 1);
    }
    // The fitted plane where it meets this view's board: n_b.X + d_b = 0 with z = 0 in the board frame.
    const Vec3 nb = cam_from_board.linear().transpose() * lasers[l].plane.normal;
    const double db = lasers[l].plane.normal.dot(cam_from_board.translation()) + lasers[l].plane.d;
    std::vector<cv::Point2d> line;
    for (int s = 0; s <= 200; ++s) {
      Vec3 x;
      if (std::abs(nb.x()) > std::abs(nb.y())) {
        const double y = h * s / 200.0;
        x = Vec3(-(db + nb.y() * y) / nb.x(), y, 0);
      } else {
        const double xx = w * s / 200.0;
        x = Vec3(xx, -(db + nb.x() * xx) / nb.y(), 0);
      }
      if (x.x() < 0 || x.x() > w || x.y() < 0 || x.y() > h) continue;
      const Eigen::Vector2d q = k.Project(cam_from_board * x) - Eigen::Vector2d(0.5, 0.5);
      line.emplace_back(q.x(), q.y());
    }
    for (std::size_t i = 1; i < line.size(); ++i) cv::line(pic, line[i - 1], line[i], c, 1, cv::LINE_AA);
    cv::putText(pic, lasers[l].line + Fmt(" plane rms %.3f mm", lasers[l].plane.rms_mm),
                cv::Point(8, 22 + 20 * static_cast<int>(l + 1)), cv::FONT_HERSHEY_SIMPLEX, 0.5, c, 1, cv::LINE_AA);
  }
  cv::putText(pic, "stripe points (all stops) and fitted planes on this view's board", cv::Point(8, 20),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  return pic;
}

// The light positions the capture's calibration typed in (calibration.lights), by id.
std::map<int, Vec3> TypedInLights(const Dataset& d) {
  std::map<int, Vec3> out;
  if (!d.calibration.is_object() || !d.calibration.contains("lights") || !d.calibration["lights"].is_array()) return out;
  for (const nlohmann::json& l : d.calibration["lights"]) {
    if (!l.contains("id") || !l.contains("position_table")) continue;
    const std::vector<double> p = l["position_table"].get<std::vector<double>>();
    if (p.size() == 3) out[l["id"].get<int>()] = Vec3(p[0], p[1], p[2]);
  }
  return out;
}

struct PosedFrame {
  const FrameTag* tag = nullptr;
  Pose3 cam_from_board = Pose3::Identity();  // identity until posed
  bool posed = false;
  bool detected = false;                     // the board was looked for already
};

// Each light's position from the board's shading in its lasers-off frames (`off`, by light id;
// the first light's frames come posed from the intrinsics, the others are detected and posed
// here through the fitted intrinsics).
std::vector<LightResult> FitLights(const Dataset& d, const BoardSpec& b, const SweepCalibration& c,
                                   std::map<int, std::vector<PosedFrame>>& off, const SweepOptions& o) {
  const std::map<int, Vec3> typed = TypedInLights(d);
  std::vector<int> ids;
  for (const auto& [id, p] : typed) ids.push_back(id);
  for (const auto& [id, frames] : off)
    if (!typed.count(id)) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  // The sampler reads the raw codes through the photometry itself: a channel clipped in the raw
  // frame is no longer at 255 once divided by its gain, and must still be left out.
  const ShadingSampler sampler(b, c.intrinsics.camera, c.photometry.photometry, o.light_samples);
  const Pose3 table_from_cam = c.axis.cam_from_table.inverse();
  std::vector<LightResult> out;
  for (int id : ids) {
    LightResult r;
    r.id = id;
    std::vector<std::vector<ShadingSample>> views;
    for (PosedFrame& f : off[id]) {
      ++r.frames;
      if (f.detected && !f.posed) continue;  // the intrinsics found no board in it
      const cv::Mat bgr = ReadFrame(d, *f.tag, cv::IMREAD_COLOR);
      if (!f.detected) {
        cv::Mat grey;
        cv::cvtColor(ReadCorrectedFrame(d, *f.tag, c.photometry.photometry), grey, cv::COLOR_BGR2GRAY);
        f.posed = BoardPoseFromDetection(DetectBoard(grey, b, o.intrinsics.min_corners), b, c.intrinsics.camera,
                                         f.cam_from_board);
      }
      if (!f.posed) continue;
      ++r.posed;
      views.push_back(sampler.Sample(bgr, f.cam_from_board, table_from_cam));
    }
    const auto t = typed.find(id);
    try {
      if (r.frames == 0)
        throw Error(Fmt("light %d: no lasers-off frames under it in the capture (the calibrate profile's lights)", id),
                    Code::kNotFound);
      r.fit = FitLightPosition(id, views, t == typed.end() ? nullptr : &t->second, o.light);
      r.fitted = true;
      r.position_table = r.fit.position_table;
    } catch (const Error& e) {
      r.note = Fmt("%s (%d frames, %d with a board pose)", e.what(), r.frames, r.posed);
      if (t == typed.end()) {
        Log("calibrate")->warn("{}; no position typed in either: the light is left out", r.note);
        continue;
      }
      r.position_table = t->second;
      r.note += "; the typed-in position is kept";
      // On stderr: `etex calibrate --json` keeps stdout for the JSON.
      Log("calibrate")->warn("{}", r.note);
    }
    out.push_back(std::move(r));
  }
  return out;
}

// The white card's photometry when the capture has white-card frames, else the typed-in one.
PhotometryFit CapturePhotometry(const Dataset& d, const SweepOptions& o, bool& fitted) {
  for (const FrameTag* t : d.Frames(Pass::kCalibration))
    if (t->subject == Subject::kWhiteCard) {
      fitted = true;
      return FitPhotometry(d, o.photometry);
    }
  fitted = false;
  PhotometryFit typed;
  ThrowIfError(DatasetPhotometry(d, typed.photometry));
  Log("calibrate")->warn("no white-card frames: the camera's response, white balance and vignetting are not "
                         "calibrated (the capture's typed-in photometry is kept)");
  return typed;
}

}  // namespace

Status SweepOptions::Check() const {
  if (Status s = intrinsics.Check(); !s.ok()) return s;
  if (Status s = plane.Check(); !s.ok()) return s;
  if (Status s = light_samples.Check(); !s.ok()) return s;
  if (Status s = light.Check(); !s.ok()) return s;
  if (min_stripe_points < 3) return {Code::kInvalidArgument, "min_stripe_points: at least 3"};
  return Status::Ok();
}

SweepCalibration CalibrateFromDataset(const Dataset& d, const BoardSpec& b, const SweepOptions& o) {
  if (b.type != BoardSpec::Type::kCharuco)
    throw Error("the rig sweep needs a ChArUco board (a chessboard's corner order is ambiguous)");
  SweepCalibration c;
  c.board = b;
  c.dataset = d.dir;
  // In capture order: FitTableAxis takes the first stop's tilt as the first placement, the one
  // table_offset_mm describes (Frames() orders by step, which mixes the tilts).
  std::vector<const FrameTag*> frames;
  for (const FrameTag* t : d.Frames(Pass::kCalibration))
    if (t->subject == Subject::kBoard) frames.push_back(t);
  std::sort(frames.begin(), frames.end(), [](const FrameTag* a, const FrameTag* b) { return a->seq < b->seq; });
  c.frames = static_cast<int>(frames.size());
  if (frames.empty()) throw Error(d.dir + ": the capture has no calibration pass of the board (profile calibrate)");
  c.photometry = CapturePhotometry(d, o, c.photometry_fitted);

  // The first light's laser-off frames: the board views; its laser-on frames by stop. The other
  // lights' laser-off frames serve their own light's fit only.
  const int first_light = frames.front()->light_id;
  std::map<int, std::vector<PosedFrame>> light_off;
  std::vector<CalibrationView> views;
  std::vector<const FrameTag*> view_tags;
  std::vector<cv::Mat> greys;
  std::map<StopKey, const FrameTag*> off_at;
  std::map<std::string, std::vector<const FrameTag*>> on_frames;
  int width = 0, height = 0;
  for (const FrameTag* t : frames) {
    if (t->light_id != first_light) {
      if (t->laser.empty()) light_off[t->light_id].push_back({t});
      continue;
    }
    if (!t->laser.empty()) {
      on_frames[t->laser].push_back(t);
      continue;
    }
    cv::Mat grey;
    cv::cvtColor(ReadCorrectedFrame(d, *t, c.photometry.photometry), grey, cv::COLOR_BGR2GRAY);
    if (width == 0) {
      width = grey.cols;
      height = grey.rows;
    }
    CalibrationView v{FrameFileName(*t), DetectBoard(grey, b, o.intrinsics.min_corners)};
    if (!v.detection.usable() || grey.cols != width || grey.rows != height) {
      c.left_out.push_back({FrameName(*t), v.detection.usable() ? "another image size" : v.detection.problem});
      light_off[first_light].push_back({t, Pose3::Identity(), false, true});
      continue;
    }
    off_at[{t->board_tilt, t->step_index}] = t;
    views.push_back(std::move(v));
    view_tags.push_back(t);
    greys.push_back(grey);
  }
  auto with_left_out = [&](const Error& e) {
    std::string msg = e.what();
    for (const LeftOutImage& l : c.left_out) msg += "\n  left out " + l.image + ": " + l.reason;
    return Error(msg, e.code() == Code::kInvalidArgument ? Code::kNotFound : e.code());
  };
  try {
    c.intrinsics = CalibrateIntrinsics(views, b, width, height, o.intrinsics);
  } catch (const Error& e) {
    throw with_left_out(e);
  }
  std::map<StopKey, Pose3> pose_at;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const FrameTag* t = view_tags[v];
    c.stops.push_back({t->board_tilt, t->commanded_angle_deg, c.intrinsics.cam_from_board[v]});
    light_off[first_light].push_back({t, c.intrinsics.cam_from_board[v], true, true});
    pose_at[{t->board_tilt, t->step_index}] = c.intrinsics.cam_from_board[v];
  }
  try {
    c.axis = FitTableAxis(c.stops, b);
  } catch (const Error& e) {
    throw with_left_out(Error("table axis: " + std::string(e.what()), e.code()));
  }

  // Lasers: every line the rig-config names, each needing stripe points on the board.
  std::vector<std::string> lines = LaserLines(d.rig_config);
  for (const auto& [line, tags] : on_frames)
    if (std::find(lines.begin(), lines.end(), line) == lines.end()) lines.push_back(line);
  StripeOptions so = o.stripe;
  if (d.rig_config.contains("range_scanner")) {
    const nlohmann::json& rs = d.rig_config["range_scanner"];
    so.vertical = rs.value("stripe", std::string("vertical")) != "horizontal";
    so.threshold = rs.value("peak_threshold", so.threshold);
    so.window = rs.value("peak_window", so.window);
  }
  for (const std::string& line : lines) {
    LaserFit f;
    f.line = line;
    for (const FrameTag* t : on_frames[line]) {
      const StopKey key{t->board_tilt, t->step_index};
      if (!off_at.count(key)) continue;  // its stop's board was not found
      const cv::Mat on = ReadFrame(d, *t, cv::IMREAD_COLOR), off = ReadFrame(d, *off_at[key], cv::IMREAD_COLOR);
      const std::vector<Vec3> pts = StripePointsOnBoard(on, off, c.intrinsics.camera, pose_at[key], b, so);
      if (!pts.empty()) ++f.frames;
      f.points.insert(f.points.end(), pts.begin(), pts.end());
    }
    if (static_cast<int>(f.points.size()) < o.min_stripe_points)
      throw with_left_out(Error(Fmt("laser %s: %zu stripe points on the board in %zu on frames (at least %d needed): "
                                    "the laser was never seen on the board",
                                    line.c_str(), f.points.size(), on_frames[line].size(), o.min_stripe_points),
                                Code::kNotFound));
    try {
      f.plane = FitPlaneRansac(f.points, o.plane);
    } catch (const Error& e) {
      throw with_left_out(Error("laser " + line + ": " + e.what(), Code::kNotFound));
    }
    c.lasers.push_back(std::move(f));
  }
  if (lines.empty()) Log("calibrate")->warn("the rig-config names no laser; no laser plane");
  c.lights = FitLights(d, b, c, light_off, o);
  c.scanner = ScannerGrid(c.intrinsics.camera, d.rig_config);

  // The picture: the corners' residuals, and the stripes over one view.
  c.picture = ResidualPicture(greys, views, c.intrinsics);
  if (!c.lasers.empty()) {
    // The first tilt's view nearest table angle 0: the board faces the camera and both stripes cross it.
    std::size_t mid = 0;
    for (std::size_t v = 0; v < views.size(); ++v)
      if (view_tags[v]->board_tilt == view_tags[0]->board_tilt &&
          std::abs(view_tags[v]->commanded_angle_deg) < std::abs(view_tags[mid]->commanded_angle_deg))
        mid = v;
    const cv::Mat stripes = StripePicture(ReadFrame(d, *view_tags[mid], cv::IMREAD_COLOR), c.intrinsics.camera,
                                          c.intrinsics.cam_from_board[mid], b, c.lasers);
    cv::Mat tile;
    const double s = static_cast<double>(c.picture.cols) / stripes.cols;
    cv::resize(stripes, tile, cv::Size(c.picture.cols, static_cast<int>(stripes.rows * s)), 0, 0, cv::INTER_AREA);
    cv::vconcat(c.picture, tile, c.picture);
  }
  return c;
}

nlohmann::json SweepCalibration::ToJson() const {
  nlohmann::json left = nlohmann::json::array();
  for (const LeftOutImage& l : left_out) left.push_back({{"frame", l.image}, {"reason", l.reason}});
  nlohmann::json lasers_j = nlohmann::json::array(), planes_j = nlohmann::json::object();
  for (const LaserFit& l : lasers) {
    lasers_j.push_back({{"line", l.line}, {"plane_cam", l.plane.PlaneCam()}});
    nlohmann::json p = l.plane.ToJson();
    p["frames"] = l.frames;
    planes_j[l.line] = p;
  }
  nlohmann::json residuals = intrinsics.ToJson();
  residuals["axis"] = axis.ToJson();
  residuals["lasers"] = planes_j;
  nlohmann::json lights_j = nlohmann::json::array(), light_res = nlohmann::json::object(),
                 light_prov = nlohmann::json::object();
  for (const LightResult& l : lights) {
    const Vec3& p = l.position_table;
    lights_j.push_back({{"id", l.id}, {"position_table", {p.x(), p.y(), p.z()}}});
    const std::string id = std::to_string(l.id);
    if (l.fitted) {
      light_res[id] = l.fit.ToJson();
      light_res[id]["frames"] = l.frames;
      light_prov[id] = Fmt("fitted from the board's shading in %d views", l.fit.views);
    } else {
      light_prov[id] = l.note;
    }
  }
  residuals["lights"] = light_res;
  if (photometry_fitted) residuals["photometry"] = photometry.ToJson();
  nlohmann::json tilts = nlohmann::json::object();
  for (const SweepStop& s : stops) tilts[std::to_string(s.sweep)] = tilts.value(std::to_string(s.sweep), 0) + 1;
  return {{"camera", {{"intrinsics", IntrinsicsToJson(intrinsics.camera)},
                      {"cam_from_table", PoseToJson(axis.cam_from_table)}}},
          {"scanner", {{"intrinsics", IntrinsicsToJson(scanner)}, {"scanner_from_table", PoseToJson(axis.cam_from_table)}}},
          {"lasers", lasers_j},
          {"lights", lights_j},
          {"photometry", PhotometryToJson(photometry.photometry)},
          {"residuals", residuals},
          {"provenance", {{"method", "sweep"}, {"dataset", dataset}, {"board", BoardSpecToJson(board)},
                          {"frames", frames}, {"views_per_tilt", tilts}, {"left_out", left},
                          {"lights", light_prov},
                          {"photometry", photometry_fitted ? Fmt("fitted from %d white-card frames at %d exposures",
                                                                 photometry.frames, photometry.exposures)
                                                           : std::string("typed in (no white-card frames)")}}}};
}

std::string WriteSweepCalibration(const std::string& path, const SweepCalibration& c) {
  return WriteCalibrationFiles(path, c.ToJson(), c.picture);
}

}  // namespace er
