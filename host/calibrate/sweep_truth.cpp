#include "host/calibrate/sweep_truth.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <tuple>
#include <vector>

#include <Eigen/SVD>

#include "common/geometry.h"
#include "host/calibrate/photometry_truth.h"

namespace er {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

double AngleDeg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDeg;
}

bool ReadJson(const std::string& path, nlohmann::json& out) {
  std::ifstream in(path);
  if (!in) return false;
  out = nlohmann::json::parse(in, nullptr, false);
  return !out.is_discarded();
}

}  // namespace

LensError CompareLenses(const Intrinsics& truth, const Intrinsics& est, int cols, int rows) {
  std::vector<Vec3> a, b;
  std::vector<Eigen::Vector2d> px;
  for (int j = 0; j <= rows; ++j) {
    for (int i = 0; i <= cols; ++i) {
      const double u = i * truth.width / static_cast<double>(cols), v = j * truth.height / static_cast<double>(rows);
      px.emplace_back(u, v);
      a.push_back(truth.Unproject(u, v).normalized());
      b.push_back(est.Unproject(u, v).normalized());
    }
  }
  Mat3 H = Mat3::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) H += b[i] * a[i].transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 R = svd.matrixU() * svd.matrixV().transpose();  // R * a ~ b
  if (R.determinant() < 0) {
    Mat3 U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  std::vector<double> err;
  for (std::size_t i = 0; i < a.size(); ++i) err.push_back((est.Project(R * a[i]) - px[i]).norm());
  std::sort(err.begin(), err.end());
  return {err[err.size() / 2], err[static_cast<std::size_t>(0.95 * (err.size() - 1))], R};
}

nlohmann::json CompareWithTruth(const Dataset& d, const SweepCalibration& c) {
  nlohmann::json truth;
  if (!ReadJson(d.dir + "/ground_truth/camera_truth.json", truth) || !truth.contains("frames") ||
      truth["frames"].empty())
    return nullptr;
  const nlohmann::json& f0 = truth["frames"][0];
  Intrinsics k;
  Pose3 cam_from_world;
  if (!IntrinsicsFromJson(f0["intrinsics"], k, "$.frames[0].intrinsics").ok() ||
      !PoseFromJson(f0["cam_from_world"], cam_from_world, "$.frames[0].cam_from_world").ok())
    return nullptr;
  const Pose3 cam_from_table = cam_from_world * TableFromWorld(f0.value("table_angle_deg", 0.0)).inverse();
  const Intrinsics& e = c.intrinsics.camera;
  const LensError lens = CompareLenses(k, e);
  nlohmann::json out;
  out["intrinsics"] = {{"fx_rel", e.fx / k.fx - 1},         {"fy_rel", e.fy / k.fy - 1},
                       {"cx_px", e.cx - k.cx},              {"cy_px", e.cy - k.cy},
                       {"lens_median_px", lens.median_px},  {"lens_p95_px", lens.p95_px}};
  // The axis: direction, and where the estimated axis meets the true table surface.
  const Vec3 ze = c.axis.cam_from_table.linear().col(2), oe = c.axis.cam_from_table.translation();
  auto axis_figures = [&](const Pose3& truth_pose) {
    const Vec3 zt = truth_pose.linear().col(2), ot = truth_pose.translation();
    const Vec3 hit = oe + ze * ((ot - oe).dot(zt) / ze.dot(zt));
    return std::make_tuple(AngleDeg(zt, ze), (hit - ot).norm() * 1e3, (hit - ot).dot(ot.normalized()) * 1e3,
                           (oe - ot).dot(zt) * 1e3);
  };
  Pose3 turned = cam_from_table;
  turned.linear() = lens.est_from_true * cam_from_table.linear();
  turned.translation() = lens.est_from_true * cam_from_table.translation();
  const auto [dir, pos, sight, height] = axis_figures(turned);
  const auto [dir_raw, pos_raw, sight_raw, height_raw] = axis_figures(cam_from_table);
  (void)sight_raw;
  (void)height_raw;
  out["axis"] = {{"direction_deg", dir},
                 {"position_mm", pos},
                 // Of that, the part along the line of sight to the true origin (pose depth errors).
                 {"position_along_sight_mm", sight},
                 {"origin_height_mm", height},
                 {"direction_raw_deg", dir_raw},
                 {"position_raw_mm", pos_raw}};
  nlohmann::json lasers = nlohmann::json::object();
  const nlohmann::json& rig = d.rig_config;
  if (rig.contains("sim") && rig["sim"].contains("lasers")) {
    for (const nlohmann::json& l : rig["sim"]["lasers"]) {
      const std::string line = l.value("line", "");
      const auto fit = std::find_if(c.lasers.begin(), c.lasers.end(), [&](const LaserFit& f) { return f.line == line; });
      if (fit == c.lasers.end() || !l.contains("plane_table")) continue;
      const std::vector<double> p = l["plane_table"].get<std::vector<double>>();
      const Vec3 nt = Vec3(p[0], p[1], p[2]);
      Vec3 n = cam_from_table.linear() * (nt / nt.norm());
      double dd = p[3] / nt.norm() - n.dot(cam_from_table.translation());
      if (n.dot(fit->plane.normal) < 0) {
        n = -n;
        dd = -dd;
      }
      // A turn about the camera centre keeps the plane's distance from it.
      lasers[line] = {{"normal_deg", AngleDeg(lens.est_from_true * n, fit->plane.normal)},
                      {"offset_mm", (fit->plane.d - dd) * 1e3},
                      {"normal_raw_deg", AngleDeg(n, fit->plane.normal)}};
    }
  }
  out["lasers"] = lasers;
  // The lights: table frame on both sides (the fit is placed by the fitted cam_from_table, whose
  // own error the axis figures give).
  nlohmann::json lights = nlohmann::json::object();
  if (rig.contains("sim") && rig["sim"].contains("lights")) {
    for (const nlohmann::json& l : rig["sim"]["lights"]) {
      const int id = l.value("id", -1);
      const auto fit = std::find_if(c.lights.begin(), c.lights.end(), [&](const LightResult& r) { return r.id == id; });
      if (fit == c.lights.end() || !l.contains("position_table")) continue;
      const std::vector<double> p = l["position_table"].get<std::vector<double>>();
      const Vec3 delta = fit->position_table - Vec3(p[0], p[1], p[2]);
      lights[std::to_string(id)] = {{"position_mm", delta.norm() * 1e3},
                                    {"delta_mm", {delta.x() * 1e3, delta.y() * 1e3, delta.z() * 1e3}},
                                    {"fitted", fit->fitted}};
    }
  }
  out["lights"] = lights;
  if (c.photometry_fitted) out["photometry"] = ComparePhotometry(rig, k, c.photometry.photometry);
  return out;
}

}  // namespace er
