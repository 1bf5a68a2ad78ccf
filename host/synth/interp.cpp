#include "host/synth/interp.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace er {

InterpMethod ParseInterpMethod(const std::string& name) {
  if (name == "linear") return InterpMethod::kLinear;
  if (name == "cubic") return InterpMethod::kCubic;
  throw Error("interpolation method \"" + name + "\" is not linear or cubic", Code::kInvalidArgument);
}

const char* InterpMethodName(InterpMethod m) { return m == InterpMethod::kLinear ? "linear" : "cubic"; }

Status InterpOptions::Check() const {
  if (!std::isfinite(max_gap_deg) || max_gap_deg < 0)
    return {Code::kInvalidArgument, "max gap must be a number >= 0 (0: 2.5 x the angle step)"};
  if (!std::isfinite(same_angle_deg) || same_angle_deg < 0 || same_angle_deg >= 1)
    return {Code::kInvalidArgument, "same-angle tolerance must be in [0, 1) degrees"};
  return Status::Ok();
}

double WrapDeg(double deg) {
  double a = std::fmod(deg, 360.0);
  if (a < 0) a += 360.0;
  return a >= 360.0 ? 0.0 : a;  // -1e-20 + 360 rounds to 360
}

double DeltaDeg(double a, double b) {
  double d = WrapDeg(b - a);
  return d > 180.0 ? d - 360.0 : d;
}

namespace {

void CheckAngle(double deg) {
  if (!std::isfinite(deg)) throw Error("table angle must be a finite number of degrees", Code::kInvalidArgument);
}

// Distinct wrapped angles, ascending; `tol` merges angles that differ by less.
std::vector<double> DistinctAngles(std::vector<double> a, double tol) {
  std::sort(a.begin(), a.end());
  std::vector<double> out;
  for (double x : a)
    if (out.empty() || x - out.back() > tol) out.push_back(x);
  if (out.size() > 1 && out.front() + 360.0 - out.back() <= tol) out.pop_back();
  return out;
}

bool LightMatches(const CellFrame& f, int light_id) { return light_id < 0 || f.light_id == light_id; }

// One sample of a cell's curve: its angle and its row in G.
struct Knot {
  double angle;
  Eigen::Index row;
};

}  // namespace

double CaptureAngleStep(const SynthModel& m, int light_id) {
  std::vector<double> a;
  for (const CellFrame& f : m.meta.poses)
    if (LightMatches(f, light_id)) a.push_back(WrapDeg(f.table_angle_deg));
  const std::vector<double> d = DistinctAngles(std::move(a), 1e-6);
  if (d.size() < 2) return 0.0;
  std::vector<double> gaps;
  for (std::size_t i = 0; i < d.size(); ++i)
    gaps.push_back(i + 1 < d.size() ? d[i + 1] - d[i] : d[0] + 360.0 - d[i]);
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
  return gaps[gaps.size() / 2];
}

std::size_t CapturedPoseAt(const SynthModel& m, double deg, int light_id, double tolerance_deg) {
  CheckAngle(deg);
  std::size_t best = SIZE_MAX;
  double best_d = tolerance_deg;
  for (std::size_t p = 0; p < m.meta.poses.size(); ++p) {
    if (!LightMatches(m.meta.poses[p], light_id)) continue;
    const double d = std::abs(DeltaDeg(m.meta.poses[p].table_angle_deg, deg));
    if (d <= best_d) best_d = d, best = p;
  }
  return best;
}

InterpolatedCoefficients::InterpolatedCoefficients(const SynthModel& m, double angle_deg, InterpMethod method,
                                                   int light_id)
    : InterpolatedCoefficients(m, angle_deg, InterpOptions{method}, light_id) {}

InterpolatedCoefficients::InterpolatedCoefficients(const SynthModel& m, double angle_deg,
                                                   const InterpOptions& options, int light_id)
    : options_(options) {
  CheckAngle(angle_deg);
  ThrowIfError(options.Check());
  angle_ = WrapDeg(angle_deg);
  max_gap_ = options.max_gap_deg > 0 ? options.max_gap_deg : 2.5 * CaptureAngleStep(m, light_id);
}

bool InterpolatedCoefficients::Row(const SynthModel& m, std::size_t cell, std::vector<float>& g,
                                   bool& approximate) const {
  const ModelCell& c = m.model.cells.at(cell);
  const Eigen::MatrixXf& G = c.basis.G;
  const int k = c.basis.k();
  if (c.poses.empty()) return false;
  g.resize(static_cast<std::size_t>(k));
  auto copy_row = [&](Eigen::Index r, bool approx) {
    for (int i = 0; i < k; ++i) g[static_cast<std::size_t>(i)] = G(r, i);
    approximate = approx;
    return true;
  };

  // The cell's knots by angle; the row nearest the angle on the way.
  std::vector<Knot> knots;
  knots.reserve(c.poses.size());
  Eigen::Index nearest = 0;
  double nearest_d = std::numeric_limits<double>::infinity();
  for (std::size_t r = 0; r < c.poses.size(); ++r) {
    const double a = WrapDeg(m.meta.poses.at(c.poses[r]).table_angle_deg);
    const double d = std::abs(DeltaDeg(a, angle_));
    if (d < nearest_d) nearest_d = d, nearest = static_cast<Eigen::Index>(r);
    knots.push_back({a, static_cast<Eigen::Index>(r)});
  }
  // At a captured angle: the stored floats themselves (bit-identical synthesis).
  if (nearest_d <= options_.same_angle_deg) return copy_row(nearest, false);

  std::sort(knots.begin(), knots.end(), [](const Knot& a, const Knot& b) { return a.angle < b.angle; });
  // Rows at the same angle (should not happen within one light) would make a zero-length span.
  knots.erase(std::unique(knots.begin(), knots.end(),
                          [&](const Knot& a, const Knot& b) { return b.angle - a.angle <= options_.same_angle_deg; }),
              knots.end());
  const std::size_t n = knots.size();
  if (n < 2) return copy_row(nearest, true);

  // Bracketing knots i0 (at or before the angle, circularly) and i1 = i0 + 1.
  const auto up = std::upper_bound(knots.begin(), knots.end(), angle_,
                                   [](double a, const Knot& k) { return a < k.angle; });
  const std::size_t i1 = static_cast<std::size_t>(up - knots.begin()) % n;
  const std::size_t i0 = (i1 + n - 1) % n;
  auto span = [&](std::size_t a, std::size_t b) {  // ccw degrees from knot a to knot b (> 0)
    const double d = WrapDeg(knots[b].angle - knots[a].angle);
    return d > 0 ? d : 360.0;
  };
  const double h = span(i0, i1);
  if (max_gap_ > 0 && h > max_gap_ + 1e-9) return copy_row(nearest, true);
  const double t = WrapDeg(angle_ - knots[i0].angle) / h;

  const Eigen::Index r0 = knots[i0].row, r1 = knots[i1].row;
  if (options_.method == InterpMethod::kLinear) {
    for (int i = 0; i < k; ++i)
      g[static_cast<std::size_t>(i)] = static_cast<float>((1.0 - t) * G(r0, i) + t * G(r1, i));
    approximate = false;
    return true;
  }

  // Cubic Hermite with Catmull-Rom tangents for non-uniform knots (per degree): the slope at a
  // knot is the secant between its neighbours. A neighbour across a gap wider than the max gap
  // (the cell not seen there) is not used: the tangent falls back to the span's own secant.
  const std::size_t im = (i0 + n - 1) % n, i2 = (i1 + 1) % n;
  const double hm = span(im, i0), h2 = span(i1, i2);
  const bool use_m = n > 2 && (max_gap_ <= 0 || hm <= max_gap_ + 1e-9);
  const bool use_2 = n > 2 && (max_gap_ <= 0 || h2 <= max_gap_ + 1e-9);
  const Eigen::Index rm = knots[im].row, r2 = knots[i2].row;
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  for (int i = 0; i < k; ++i) {
    const double g0 = G(r0, i), g1 = G(r1, i);
    const double secant = (g1 - g0) / h;
    const double m0 = use_m ? (g1 - G(rm, i)) / (hm + h) : secant;
    const double m1 = use_2 ? (G(r2, i) - g0) / (h + h2) : secant;
    g[static_cast<std::size_t>(i)] = static_cast<float>(h00 * g0 + h10 * h * m0 + h01 * g1 + h11 * h * m1);
  }
  approximate = false;
  return true;
}

namespace {

struct TablePose {
  double angle;           // wrapped
  std::size_t pose;       // index in the pose table
  Eigen::Quaterniond q;   // rotation of cam_from_table
  Vec3 t;                 // translation of cam_from_table
};

std::vector<TablePose> CamFromTableSamples(const SynthModel& m, int light_id) {
  std::vector<TablePose> out;
  for (std::size_t p = 0; p < m.meta.poses.size(); ++p) {
    const CellFrame& f = m.meta.poses[p];
    if (!LightMatches(f, light_id)) continue;
    const Pose3 cam_from_table = f.cam_from_world * TableFromWorld(f.table_angle_deg).inverse();
    out.push_back({WrapDeg(f.table_angle_deg), p, Eigen::Quaterniond(cam_from_table.linear()).normalized(),
                   cam_from_table.translation()});
  }
  if (out.empty())
    throw Error("the model has no poses" + (light_id >= 0 ? " of light " + std::to_string(light_id) : std::string()),
                Code::kInvalidArgument);
  std::sort(out.begin(), out.end(), [](const TablePose& a, const TablePose& b) { return a.angle < b.angle; });
  return out;
}

Pose3 MakePose(const Eigen::Quaterniond& q, const Vec3& t) {
  Pose3 p = Pose3::Identity();
  p.linear() = q.normalized().toRotationMatrix();
  p.translation() = t;
  return p;
}

std::size_t NearestSample(const std::vector<TablePose>& s, double angle) {
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double d = std::abs(DeltaDeg(s[i].angle, angle));
    if (d < best_d) best_d = d, best = i;
  }
  return best;
}

}  // namespace

Pose3 CamFromWorldAtAngle(const SynthModel& m, double angle_deg, int light_id, CamPoseMode mode) {
  CheckAngle(angle_deg);
  const std::vector<TablePose> s = CamFromTableSamples(m, light_id);
  const double a = WrapDeg(angle_deg);
  const std::size_t near = NearestSample(s, a);
  const double near_d = std::abs(DeltaDeg(s[near].angle, a));
  if (mode != CamPoseMode::kMean && near_d <= 1e-6) return m.meta.poses[s[near].pose].cam_from_world;
  const Pose3 table_from_world = TableFromWorld(angle_deg);
  if (mode == CamPoseMode::kNearest || s.size() == 1)
    return MakePose(s[near].q, s[near].t) * table_from_world;
  if (mode == CamPoseMode::kMean) {
    // Quaternion mean (sign-aligned sum, normalised): for rotations this close together it is
    // the chordal L2 mean to second order, and nothing here needs more.
    Eigen::Vector4d q = Eigen::Vector4d::Zero();
    Vec3 t = Vec3::Zero();
    for (const TablePose& p : s) {
      Eigen::Vector4d c = p.q.coeffs();
      if (c.dot(s[0].q.coeffs()) < 0) c = -c;
      q += c;
      t += p.t;
    }
    const Eigen::Quaterniond qm(q[3], q[0], q[1], q[2]);
    return MakePose(qm, t / static_cast<double>(s.size())) * table_from_world;
  }
  const std::size_t n = s.size();
  const auto up = std::upper_bound(s.begin(), s.end(), a, [](double x, const TablePose& p) { return x < p.angle; });
  const std::size_t i1 = static_cast<std::size_t>(up - s.begin()) % n;
  const std::size_t i0 = (i1 + n - 1) % n;
  double h = WrapDeg(s[i1].angle - s[i0].angle);
  if (h <= 0) h = 360.0;
  const double t = WrapDeg(a - s[i0].angle) / h;
  return MakePose(s[i0].q.slerp(t, s[i1].q), (1 - t) * s[i0].t + t * s[i1].t) * table_from_world;
}

Intrinsics IntrinsicsAtAngle(const SynthModel& m, double angle_deg, int light_id) {
  CheckAngle(angle_deg);
  const std::vector<TablePose> s = CamFromTableSamples(m, light_id);
  return m.meta.poses[s[NearestSample(s, WrapDeg(angle_deg))].pose].intrinsics;
}

}  // namespace er
