#pragma once
// Private to host/reconstruct's .cpp files: conversions to and from Open3D types. Never include
// this from a public header (the rest of the host does not compile Open3D headers).
#include <memory>

#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>

#include "common/mesh.h"
#include "host/reconstruct/scan_cloud.h"

namespace er::o3d {

inline std::shared_ptr<open3d::geometry::PointCloud> ToPointCloud(const ScanCloud& scan) {
  auto pcd = std::make_shared<open3d::geometry::PointCloud>();
  pcd->points_ = scan.points;
  pcd->normals_ = scan.normals;
  return pcd;
}

// Voxel downsampling averages normals; put them back to unit length.
inline std::shared_ptr<open3d::geometry::PointCloud> Downsample(
    const open3d::geometry::PointCloud& pcd, double voxel) {
  if (voxel <= 0.0) return std::make_shared<open3d::geometry::PointCloud>(pcd);
  auto out = pcd.VoxelDownSample(voxel);
  out->NormalizeNormals();
  return out;
}

inline open3d::geometry::TriangleMesh ToOpen3D(const TriMesh& m) {
  open3d::geometry::TriangleMesh out;
  out.vertices_.reserve(m.vertices.size());
  for (const auto& v : m.vertices) out.vertices_.push_back(v.cast<double>());
  out.triangles_.assign(m.faces.begin(), m.faces.end());
  return out;
}

inline TriMesh FromOpen3D(const open3d::geometry::TriangleMesh& m) {
  TriMesh out;
  out.vertices.reserve(m.vertices_.size());
  for (const auto& v : m.vertices_) out.vertices.push_back(v.cast<float>());
  out.faces.assign(m.triangles_.begin(), m.triangles_.end());
  return out;
}

}  // namespace er::o3d
