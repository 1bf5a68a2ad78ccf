#include "host/calibrate/scale_check.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "host/reconstruct/profile_frame.h"

namespace er {
namespace {

// Every profile point in the table frame, with the name of the laser that drew it.
struct TablePoints {
  std::vector<Vec3> points;
  std::vector<int> laser;           // index into names
  std::vector<std::string> names;
  int profiles = 0;
};

TablePoints ReadTablePoints(const Dataset& d) {
  std::vector<const FrameTag*> frames;
  for (const FrameTag* t : d.Frames(Pass::kRange))
    if (IsProfileFrame(*t)) frames.push_back(t);
  if (frames.empty())
    throw Error(d.dir + ": the capture has no line-laser range pass (capture the reference ball with the "
                        "check profile on a rig whose range_scanner is line-laser)",
                Code::kNotFound);
  Pose3 cam_from_table;
  if (Status s = ProfilePlacement(d, cam_from_table); !s.ok()) throw Error(s.message(), Code::kNotFound);
  const Pose3 table_from_cam = cam_from_table.inverse();
  TablePoints out;
  for (const LaserProfile& p : ReadProfileFrames(d, frames, out.names)) {
    const Pose3 world_from_table = TableFromWorld(p.angle_deg).inverse();
    for (const Vec3& x : p.points_cam) {
      const Vec3 q = world_from_table * (table_from_cam * x);
      if (!q.allFinite()) continue;
      out.points.push_back(q);
      out.laser.push_back(p.laser);
    }
    ++out.profiles;
  }
  return out;
}

// Height above the table top: the plane of the low points when they make one (normal up), else z.
struct TableTop {
  bool fitted = false;
  Vec3 normal = Vec3::UnitZ();
  double d = 0;
  double Height(const Vec3& p) const { return normal.dot(p) + d; }
};

TableTop FindTableTop(const std::vector<Vec3>& points, const ScaleCheckOptions& o) {
  std::vector<Vec3> low;
  for (const Vec3& p : points)
    if (p.z() < o.table_band_m) low.push_back(p);
  TableTop t;
  // Fewer low points than a table in view gives (thousands): too few to tell it from the ball's foot.
  if (low.size() < 100) return t;
  try {
    const PlaneFit f = FitPlaneRansac(low, o.table_plane);
    const double sign = f.normal.z() < 0 ? -1.0 : 1.0;
    // A plane far from level is the ball's side or a seat, not the table.
    if (sign * f.normal.z() < std::cos(10.0 * M_PI / 180)) return t;
    t.fitted = true;
    t.normal = sign * f.normal;
    t.d = sign * f.d;
  } catch (const Error&) {
    // No plane holds half of the low points: no table in view; z = 0 it is.
  }
  return t;
}

// Each laser's table top, and which of its points lie above it.
std::vector<LaserSphere> FindTableTops(const TablePoints& tp, const ScaleCheckOptions& o, std::vector<int>& above) {
  std::vector<LaserSphere> out(tp.names.size());
  for (std::size_t l = 0; l < out.size(); ++l) {
    std::vector<int> idx;
    std::vector<Vec3> pts;
    for (std::size_t i = 0; i < tp.points.size(); ++i)
      if (tp.laser[i] == static_cast<int>(l)) {
        idx.push_back(static_cast<int>(i));
        pts.push_back(tp.points[i]);
      }
    const TableTop t = FindTableTop(pts, o);
    LaserSphere& s = out[l];
    s.laser = tp.names[l];
    s.table_fitted = t.fitted;
    s.table_height_mm = t.fitted ? -1e3 * t.d / t.normal.z() : 0.0;
    s.table_tilt_deg = std::acos(std::min(1.0, t.normal.z())) * 180 / M_PI;
    for (int i : idx)
      if (t.Height(tp.points[i]) > o.table_margin_m) {
        above.push_back(i);
        ++s.points;
      }
  }
  std::sort(above.begin(), above.end());
  return out;
}

void FitEachLaser(const TablePoints& tp, const std::vector<int>& above, const SphereFitOptions& o,
                  std::vector<LaserSphere>& lasers) {
  std::vector<std::vector<Vec3>> pts(lasers.size());
  for (int i : above) pts[static_cast<std::size_t>(tp.laser[i])].push_back(tp.points[i]);
  for (std::size_t l = 0; l < lasers.size(); ++l) {
    try {
      const SphereFit f = FitSphere(pts[l], o);
      lasers[l].diameter_mm = 2e3 * f.radius;
      lasers[l].centre = f.centre;
      lasers[l].rms_mm = f.rms * 1e3;
    } catch (const Error& e) {
      lasers[l].note = e.what();
    }
  }
}

}  // namespace

Status ScaleCheckOptions::Check() const {
  if (!(table_margin_m >= 0)) return {Code::kInvalidArgument, "scale check table_margin_m must be >= 0"};
  if (!(table_band_m > 0)) return {Code::kInvalidArgument, "scale check table_band_m must be > 0"};
  if (!(target_pct > 0)) return {Code::kInvalidArgument, "scale check target_pct must be > 0"};
  ER_RETURN_IF_ERROR(table_plane.Check());
  return fit.Check();
}

nlohmann::json ScaleCheck::ToJson() const {
  nlohmann::json per = nlohmann::json::array();
  for (const LaserSphere& l : lasers) {
    nlohmann::json j = {{"laser", l.laser},
                        {"table", {{"fitted", l.table_fitted}, {"height_mm", l.table_height_mm},
                                   {"tilt_deg", l.table_tilt_deg}}},
                        {"points", l.points}};
    if (l.note.empty()) {
      j["diameter_mm"] = l.diameter_mm;
      j["centre_table_m"] = {l.centre.x(), l.centre.y(), l.centre.z()};
      j["rms_mm"] = l.rms_mm;
    } else {
      j["note"] = l.note;
    }
    per.push_back(j);
  }
  nlohmann::json j = {{"profiles", profiles},
                      {"points", points},
                      {"inliers", fit.inliers},
                      {"diameter_mm", diameter_mm},
                      {"rms_mm", fit.rms * 1e3},
                      {"centre_table_m", {fit.centre.x(), fit.centre.y(), fit.centre.z()}},
                      {"axis_distance_mm", axis_distance_mm},
                      {"lasers", per},
                      {"laser_centres_mm", laser_centres_mm},
                      {"target_pct", target_pct}};
  if (reference) {
    j["reference"] = {{"type", ReferenceTypeName(reference->type)}, {"diameter_mm", reference->diameter_mm}};
    j["error_mm"] = error_mm;
    j["error_pct"] = error_pct;
    j["within_target"] = within_target;
  }
  return j;
}

ScaleCheck CheckScale(const Dataset& d, const std::optional<ReferenceObject>& reference,
                      const ScaleCheckOptions& o) {
  ThrowIfError(o.Check());
  const TablePoints tp = ReadTablePoints(d);
  ScaleCheck c;
  std::vector<int> above;
  c.lasers = FindTableTops(tp, o, above);
  std::vector<Vec3> points;
  for (int i : above) points.push_back(tp.points[i]);
  c.profiles = tp.profiles;
  c.points = static_cast<int>(points.size());
  c.fit = FitSphere(points, o.fit);
  c.diameter_mm = 2e3 * c.fit.radius;
  c.axis_distance_mm = 1e3 * c.fit.centre.head<2>().norm();
  FitEachLaser(tp, above, o.fit, c.lasers);
  for (std::size_t a = 0; a < c.lasers.size(); ++a)
    for (std::size_t b = a + 1; b < c.lasers.size(); ++b)
      if (c.lasers[a].note.empty() && c.lasers[b].note.empty())
        c.laser_centres_mm = std::max(c.laser_centres_mm, 1e3 * (c.lasers[a].centre - c.lasers[b].centre).norm());
  c.target_pct = o.target_pct;
  c.reference = reference;
  if (reference) {
    c.error_mm = c.diameter_mm - reference->diameter_mm;
    c.error_pct = 100.0 * c.error_mm / reference->diameter_mm;
    c.within_target = std::abs(c.error_pct) <= o.target_pct;
  }
  return c;
}

}  // namespace er
