// Line-laser profiles to one world-frame cloud on Open3D: outlier removal, hybrid-search normals
// faced to each point's camera.
#include "host/reconstruct/profile_cloud.h"

#include <cmath>

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>

namespace er {
namespace {

// Keeps the listed entries of every per-point array.
struct Points {
  open3d::geometry::PointCloud pcd;
  std::vector<Eigen::Vector3d> viewpoints;
  std::vector<float> intensity;

  void Keep(const std::vector<std::size_t>& keep) {
    open3d::geometry::PointCloud p;
    std::vector<Eigen::Vector3d> v;
    std::vector<float> in;
    p.points_.reserve(keep.size());
    for (std::size_t i : keep) {
      p.points_.push_back(pcd.points_[i]);
      if (pcd.HasNormals()) p.normals_.push_back(pcd.normals_[i]);
      v.push_back(viewpoints[i]);
      in.push_back(intensity[i]);
    }
    pcd = std::move(p);
    viewpoints = std::move(v);
    intensity = std::move(in);
  }
};

}  // namespace

Status ProfileCloudOptions::Check() const {
  if (!(table_margin >= 0.0)) return {Code::kInvalidArgument, "table_margin must be >= 0"};
  if (outlier_neighbours < 0) return {Code::kInvalidArgument, "outlier_neighbours must be >= 0"};
  if (!(outlier_std_ratio > 0.0))
    return {Code::kInvalidArgument, "outlier_std_ratio must be > 0"};
  if (radius_min_points < 0) return {Code::kInvalidArgument, "radius_min_points must be >= 0"};
  if (radius_min_points > 0 && !(outlier_radius > 0.0))
    return {Code::kInvalidArgument, "outlier_radius must be > 0"};
  if (!(normal_radius > 0.0)) return {Code::kInvalidArgument, "normal_radius must be > 0"};
  if (normal_max_nn < 3) return {Code::kInvalidArgument, "normal_max_nn must be >= 3"};
  if (propagate_neighbours < 0)
    return {Code::kInvalidArgument, "propagate_neighbours must be >= 0"};
  if (!(max_grazing_deg > 0.0 && max_grazing_deg <= 90.0))
    return {Code::kInvalidArgument, "max_grazing_deg must be in (0, 90]"};
  return Status::Ok();
}

ProfileCloud MakeProfileCloud(const std::vector<LaserProfile>& profiles,
                              const Pose3& cam_from_table, const ProfileCloudOptions& o) {
  ThrowIfError(o.Check());
  ProfileCloud out;
  Points pts;
  bool has_intensity = false;
  const Pose3 table_from_cam = cam_from_table.inverse();
  for (std::size_t k = 0; k < profiles.size(); ++k) {
    const LaserProfile& p = profiles[k];
    if (!p.intensity.empty() && p.intensity.size() != p.points_cam.size())
      throw Error("profile " + std::to_string(k) + ": " + std::to_string(p.intensity.size()) +
                  " intensities for " + std::to_string(p.points_cam.size()) + " points");
    const Pose3 world_from_table = TableFromWorld(p.angle_deg).inverse();
    const Pose3 world_from_cam = world_from_table * table_from_cam;
    const Eigen::Vector3d centre = world_from_cam.translation();
    for (std::size_t i = 0; i < p.points_cam.size(); ++i) {
      ++out.profile_points;
      const Eigen::Vector3d t = table_from_cam * p.points_cam[i];
      if (!t.allFinite()) continue;
      if (t.z() <= o.table_margin) {
        ++out.dropped_table;
        continue;
      }
      pts.pcd.points_.push_back(world_from_table * t);
      pts.viewpoints.push_back(centre);
      pts.intensity.push_back(p.intensity.empty() ? 0.0f : p.intensity[i]);
      has_intensity = has_intensity || !p.intensity.empty();
    }
  }
  if (pts.pcd.points_.empty()) throw Error("the profiles hold no points above the table");

  const std::size_t before = pts.pcd.points_.size();
  if (o.outlier_neighbours > 0 && before > std::size_t(o.outlier_neighbours))
    pts.Keep(std::get<1>(pts.pcd.RemoveStatisticalOutliers(o.outlier_neighbours,
                                                            o.outlier_std_ratio)));
  if (o.radius_min_points > 0)
    pts.Keep(std::get<1>(pts.pcd.RemoveRadiusOutliers(o.radius_min_points, o.outlier_radius)));
  out.dropped_outliers = before - pts.pcd.points_.size();
  if (pts.pcd.points_.size() < 3) throw Error("the profiles hold no points after outlier removal");

  pts.pcd.EstimateNormals(
      open3d::geometry::KDTreeSearchParamHybrid(o.normal_radius, o.normal_max_nn));
  // The share of normals facing away from the camera that saw their point.
  auto away_share = [&] {
    std::size_t away = 0;
    for (std::size_t i = 0; i < pts.pcd.points_.size(); ++i)
      away += pts.pcd.normals_[i].dot(pts.viewpoints[i] - pts.pcd.points_[i]) < 0 ? 1 : 0;
    return double(away) / pts.pcd.points_.size();
  };
  for (std::size_t i = 0; i < pts.pcd.points_.size(); ++i) {
    Eigen::Vector3d& n = pts.pcd.normals_[i];
    if (n.dot(pts.viewpoints[i] - pts.pcd.points_[i]) < 0) n = -n;
  }
  if (o.propagate_neighbours > 0) {
    // The MST keeps neighbours consistent where facing the camera alone can flip a normal the
    // wrong way (one nearly perpendicular to its ray); it may settle on the inverse
    // orientation as a whole, so the cameras vote on the sign once more.
    pts.pcd.OrientNormalsConsistentTangentPlane(o.propagate_neighbours);
    if (away_share() > 0.5)
      for (auto& n : pts.pcd.normals_) n = -n;
  }

  // Grazing points: the ray to the camera nearly in the tangent plane.
  const double cos_max = std::cos(o.max_grazing_deg * M_PI / 180.0);
  std::vector<std::size_t> keep;
  keep.reserve(pts.pcd.points_.size());
  for (std::size_t i = 0; i < pts.pcd.points_.size(); ++i) {
    const Eigen::Vector3d ray = (pts.viewpoints[i] - pts.pcd.points_[i]).normalized();
    if (pts.pcd.normals_[i].dot(ray) >= cos_max) keep.push_back(i);
  }
  out.dropped_grazing = pts.pcd.points_.size() - keep.size();
  pts.Keep(keep);
  if (pts.pcd.points_.empty()) throw Error("the profiles hold no points after the grazing filter");

  ScanCloud& c = out.cloud;
  c.grid_points = out.profile_points;
  c.dropped_outliers = out.dropped_outliers;
  c.dropped_grazing = out.dropped_grazing;
  c.points = std::move(pts.pcd.points_);
  c.normals = std::move(pts.pcd.normals_);
  c.reflectance = std::move(pts.intensity);
  c.has_reflectance = has_intensity;
  out.viewpoints = std::move(pts.viewpoints);
  return out;
}

}  // namespace er
