// The per-scan step: grid normals, grazing-angle and outlier filters (Open3D's statistical
// outlier removal).
#include <cmath>

#include <open3d/geometry/PointCloud.h>

#include "host/reconstruct/scan_cloud.h"

namespace er {

ScanCloud MakeScanCloud(const RangeScan& scan, const ScanCloudOptions& o) {
  ThrowIfError(o.Check());
  if (scan.ValidCount() == 0) throw Error("range scan has no points");
  ScanCloud out;
  const std::vector<Eigen::Vector3d> normals =
      GridNormals(scan, o, &out.row_spacing, &out.col_spacing);
  const std::vector<std::uint8_t> edge =
      GridEdgeMask(scan, o, out.row_spacing, out.col_spacing);
  const double cos_max = std::cos(o.max_grazing_deg * M_PI / 180.0);
  const Eigen::Vector3d view = o.view_direction.normalized();
  std::vector<float> refl;
  open3d::geometry::PointCloud pcd;
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    if (!scan.valid[i]) continue;
    ++out.grid_points;
    if (normals[i].isZero()) {
      ++out.dropped_no_normal;
      continue;
    }
    if (edge[i]) {
      ++out.dropped_edge;
      continue;
    }
    const Eigen::Vector3d p = scan.points[i].cast<double>();
    const Eigen::Vector3d to_scanner = o.perspective ? Eigen::Vector3d(-p.normalized()) : view;
    if (normals[i].dot(to_scanner) < cos_max) {
      ++out.dropped_grazing;
      continue;
    }
    pcd.points_.push_back(p);
    pcd.normals_.push_back(normals[i]);
    refl.push_back(scan.reflectance.empty() ? 0.0f : scan.reflectance[i]);
  }
  std::vector<std::size_t> keep;
  if (o.outlier_neighbours > 0 && pcd.points_.size() > std::size_t(o.outlier_neighbours)) {
    keep = std::get<1>(pcd.RemoveStatisticalOutliers(o.outlier_neighbours, o.outlier_std_ratio));
  } else {
    keep.resize(pcd.points_.size());
    for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = i;
  }
  out.dropped_outliers = pcd.points_.size() - keep.size();
  out.points.reserve(keep.size());
  for (std::size_t i : keep) {
    out.points.push_back(pcd.points_[i]);
    out.normals.push_back(pcd.normals_[i]);
    out.reflectance.push_back(refl[i]);
    if (refl[i] != 0.0f) out.has_reflectance = true;
  }
  if (out.points.empty()) throw Error("range scan has no points left after filtering");
  return out;
}

}  // namespace er
