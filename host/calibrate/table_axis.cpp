#include "host/calibrate/table_axis.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Dense>

namespace er {
namespace {

struct Track {
  std::vector<Vec3> points;  // camera frame, one per stop
};

// The corner circles: one per (sweep, corner id), in stop order.
std::map<std::pair<int, int>, Track> Tracks(const std::vector<SweepStop>& stops, const BoardSpec& b) {
  std::map<std::pair<int, int>, Track> tracks;
  for (const SweepStop& s : stops) {
    for (const BoardCorner& c : BoardCorners(b)) {
      Track& t = tracks[{s.sweep, c.id}];
      t.points.push_back(s.cam_from_board * c.position);
    }
  }
  return tracks;
}

Vec3 Mean(const std::vector<Vec3>& p) {
  Vec3 m = Vec3::Zero();
  for (const Vec3& x : p) m += x;
  return m / static_cast<double>(p.size());
}

// The axis, up as the commanded angles say: every pair of stops of one sweep turned the board
// by R_later R_earlier^T = a rotation about the axis by the angle difference, positive about +z
// of the table frame when the table turns counter-clockwise. The mean of those rotation axes,
// each weighted by its angle squared (a larger turn fixes its axis better). On synthetic sweeps
// this direction is 2-4 times closer to the truth than the normal of the corners' circle planes,
// whose heights carry each pose's depth error.
Vec3 MeanTurnAxis(const std::vector<SweepStop>& stops) {
  Vec3 acc = Vec3::Zero();
  for (const SweepStop& a : stops) {
    for (const SweepStop& c : stops) {
      if (a.sweep != c.sweep || c.angle_deg < a.angle_deg + 5) continue;
      const Eigen::AngleAxisd turn(Mat3(c.cam_from_board.linear() * a.cam_from_board.linear().transpose()));
      acc += turn.axis() * turn.angle() * turn.angle();
    }
  }
  return acc.normalized();
}

// Kasa's algebraic circle fit, one centre shared by every track (they all turn about the same
// axis) and a radius per track, in the plane (e1, e2) through `origin`: linear least squares
// u^2 + v^2 = 2 cu u + 2 cv v + c_t. Far better conditioned than a centre per track: a corner's
// arc of the sweep's 80 degrees hardly fixes its own centre.
Vec3 FitCommonCentre(const std::map<std::pair<int, int>, Track>& tracks, const Vec3& origin, const Vec3& e1,
                     const Vec3& e2, std::vector<double>& radius) {
  int rows = 0;
  for (const auto& [key, t] : tracks) rows += static_cast<int>(t.points.size());
  const int nt = static_cast<int>(tracks.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, 2 + nt);
  Eigen::VectorXd rhs(rows);
  int r = 0, ti = 0;
  for (const auto& [key, t] : tracks) {
    for (const Vec3& p : t.points) {
      const Vec3 d = p - origin;
      const double u = d.dot(e1), v = d.dot(e2);
      A(r, 0) = 2 * u;
      A(r, 1) = 2 * v;
      A(r, 2 + ti) = 1;
      rhs(r++) = u * u + v * v;
    }
    ++ti;
  }
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(rhs);
  radius.resize(static_cast<std::size_t>(nt));
  for (int i = 0; i < nt; ++i) radius[static_cast<std::size_t>(i)] = std::sqrt(std::max(0.0, x(2 + i) + x(0) * x(0) + x(1) * x(1)));
  return origin + x(0) * e1 + x(1) * e2;
}

double Wrap180(double deg) { return std::remainder(deg, 360.0); }

void CheckStops(const std::vector<SweepStop>& stops) {
  std::map<int, std::vector<double>> angles;
  for (const SweepStop& s : stops) angles[s.sweep].push_back(s.angle_deg);
  if (angles.empty()) throw Error("no sweep stops", Code::kNotFound);
  for (const auto& [sweep, a] : angles) {
    const auto [lo, hi] = std::minmax_element(a.begin(), a.end());
    if (a.size() < 3 || *hi - *lo < 10)
      throw Error("sweep " + std::to_string(sweep) + ": " + std::to_string(a.size()) + " stops over " +
                      std::to_string(*hi - *lo) + " deg; the axis needs >= 3 stops over >= 10 deg",
                  Code::kNotFound);
  }
}

// Corners off their circle's plane (across the axis n through p) and off their circle.
void CircleResiduals(const std::map<std::pair<int, int>, Track>& tracks, const Vec3& n, const Vec3& p,
                     const std::vector<double>& radius, TableAxisFit& f) {
  double plane_ss = 0, circle_ss = 0;
  int samples = 0;
  std::size_t ti = 0;
  for (const auto& [key, t] : tracks) {
    const double h0 = (Mean(t.points) - p).dot(n);
    for (const Vec3& q : t.points) {
      const Vec3 d = q - p;
      const double h = d.dot(n);
      plane_ss += (h - h0) * (h - h0);
      circle_ss += std::pow((d - h * n).norm() - radius[ti], 2);
      ++samples;
    }
    ++ti;
  }
  f.tracks = static_cast<int>(tracks.size());
  f.plane_rms_mm = std::sqrt(plane_ss / samples) * 1e3;
  f.circle_rms_mm = std::sqrt(circle_ss / samples) * 1e3;
}

// The table frame on the axis (n through p): see table_axis.h for x and the origin.
Pose3 TableFrame(const std::vector<SweepStop>& stops, const BoardSpec& b, const Vec3& n, const Vec3& p) {
  const int first = stops.front().sweep;
  Vec3 x = Vec3::Zero();
  double height = 0;
  int count = 0;
  for (const SweepStop& s : stops) {
    if (s.sweep != first) continue;
    // The board's x at angle 0: this stop's turned back by its angle, into the table plane.
    const Vec3 bx = Eigen::AngleAxisd(-s.angle_deg * M_PI / 180, n) * s.cam_from_board.linear().col(0);
    x += bx - bx.dot(n) * n;
    for (int col = 0; col < b.inner_x(); ++col) {
      height += (s.cam_from_board * BoardCornerPosition(b, (b.inner_y() - 1) * b.inner_x() + col) - p).dot(n);
      ++count;
    }
  }
  x.normalize();
  Pose3 cam_from_table = Pose3::Identity();
  cam_from_table.linear().col(0) = x;
  cam_from_table.linear().col(1) = n.cross(x);
  cam_from_table.linear().col(2) = n;
  // table_offset_mm below the mean height of the first placement's lowest row of corners.
  cam_from_table.translation() = p + (height / count - b.table_offset_mm * 1e-3) * n;
  return cam_from_table;
}

// The board's turned angle at each stop of the first placement against its commanded angle,
// after one common offset.
double AngleRmsDeg(const std::vector<SweepStop>& stops, const Pose3& cam_from_table) {
  std::vector<double> diff;
  for (const SweepStop& s : stops) {
    if (s.sweep != stops.front().sweep) continue;
    const Vec3 bx = cam_from_table.linear().transpose() * s.cam_from_board.linear().col(0);
    diff.push_back(Wrap180(std::atan2(bx.y(), bx.x()) * 180 / M_PI - s.angle_deg));
  }
  double mean = 0, ss = 0;
  for (double d : diff) mean += d / static_cast<double>(diff.size());
  for (double d : diff) ss += (d - mean) * (d - mean);
  return std::sqrt(ss / static_cast<double>(diff.size()));
}

}  // namespace

TableAxisFit FitTableAxis(const std::vector<SweepStop>& stops, const BoardSpec& b) {
  CheckStops(stops);
  TableAxisFit f;
  const Vec3 n = MeanTurnAxis(stops);
  // The angles say which way is up; an upright board says so too (its y runs down the page).
  if (stops.front().cam_from_board.linear().col(1).dot(n) > 0)
    throw Error("the table turns clockwise seen from above as its angle grows (or the board stands upside down): "
                "the table frame needs angles that grow counter-clockwise; reverse the turntable's direction",
                Code::kInvalidArgument);
  f.axis_cam = n;
  const std::map<std::pair<int, int>, Track> tracks = Tracks(stops, b);
  Vec3 all_mean = Vec3::Zero();
  for (const auto& [key, t] : tracks) all_mean += Mean(t.points) / static_cast<double>(tracks.size());
  const Vec3 e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  std::vector<double> radius;
  const Vec3 axis_point = FitCommonCentre(tracks, all_mean, e1, e2, radius);
  CircleResiduals(tracks, n, axis_point, radius, f);
  f.cam_from_table = TableFrame(stops, b, n, axis_point);
  f.angle_rms_deg = AngleRmsDeg(stops, f.cam_from_table);
  return f;
}

nlohmann::json TableAxisFit::ToJson() const {
  return {{"axis_cam", {axis_cam.x(), axis_cam.y(), axis_cam.z()}},
          {"plane_rms_mm", plane_rms_mm},
          {"circle_rms_mm", circle_rms_mm},
          {"angle_rms_deg", angle_rms_deg},
          {"tracks", tracks}};
}

}  // namespace er
