// Unorganised scans (imported point clouds and meshes): normals from the faces, the file, or
// Open3D's k-nearest-neighbour estimate oriented consistently and outward.
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>

#include "host/reconstruct/scan_cloud.h"

namespace er {

ScanCloud MakeScanCloudFromMesh(const TriMesh& mesh, const ScanCloudOptions& o) {
  ThrowIfError(o.Check());
  if (mesh.vertices.empty()) throw Error("point cloud has no points");
  TriMesh m = mesh;
  if (!m.faces.empty()) m.ComputeNormals();
  open3d::geometry::PointCloud pcd;
  for (const auto& v : m.vertices) pcd.points_.push_back(v.cast<double>());
  const bool have_normals = m.normals.size() == m.vertices.size();
  if (have_normals) {
    for (const auto& n : m.normals) pcd.normals_.push_back(n.cast<double>());
  } else {
    pcd.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(20));
    if (pcd.points_.size() > 10) pcd.OrientNormalsConsistentTangentPlane(10);
    // Consistent, but maybe all inward: a scanned surface faces away from its centroid.
    const Eigen::Vector3d c = pcd.GetCenter();
    double out_votes = 0;
    for (std::size_t i = 0; i < pcd.points_.size(); ++i)
      out_votes += pcd.normals_[i].dot(pcd.points_[i] - c) >= 0 ? 1 : -1;
    if (out_votes < 0)
      for (auto& n : pcd.normals_) n = -n;
  }
  ScanCloud out;
  out.grid_points = m.vertices.size();
  std::vector<float> refl;
  open3d::geometry::PointCloud kept;
  for (std::size_t i = 0; i < pcd.points_.size(); ++i) {
    if (!(pcd.normals_[i].norm() > 0.5)) {  // a vertex on no face, or a zero normal in the file
      ++out.dropped_no_normal;
      continue;
    }
    kept.points_.push_back(pcd.points_[i]);
    kept.normals_.push_back(pcd.normals_[i].normalized());
    refl.push_back(m.reflectance.size() == m.vertices.size() ? m.reflectance[i] : 0.0f);
  }
  std::vector<std::size_t> keep;
  if (o.outlier_neighbours > 0 && kept.points_.size() > std::size_t(o.outlier_neighbours)) {
    keep = std::get<1>(kept.RemoveStatisticalOutliers(o.outlier_neighbours, o.outlier_std_ratio));
  } else {
    for (std::size_t i = 0; i < kept.points_.size(); ++i) keep.push_back(i);
  }
  out.dropped_outliers = kept.points_.size() - keep.size();
  for (std::size_t i : keep) {
    out.points.push_back(kept.points_[i]);
    out.normals.push_back(kept.normals_[i]);
    out.reflectance.push_back(refl[i]);
    if (refl[i] != 0.0f) out.has_reflectance = true;
  }
  if (out.points.empty()) throw Error("point cloud has no points left after filtering");
  return out;
}

}  // namespace er
