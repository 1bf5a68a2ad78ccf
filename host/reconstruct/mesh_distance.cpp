#include "host/reconstruct/mesh_distance.h"

#include <algorithm>
#include <cmath>

#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/RaycastingScene.h>

#include "common/status.h"

namespace er {

std::vector<double> PointToSurfaceDistances(const TriMesh& surface,
                                            const std::vector<Eigen::Vector3f>& points) {
  if (surface.faces.empty()) throw Error("distance to a mesh without faces");
  namespace core = open3d::core;
  std::vector<float> v;
  v.reserve(surface.vertices.size() * 3);
  for (const auto& p : surface.vertices) v.insert(v.end(), {p.x(), p.y(), p.z()});
  std::vector<std::uint32_t> f;
  f.reserve(surface.faces.size() * 3);
  for (const auto& t : surface.faces)
    f.insert(f.end(), {std::uint32_t(t(0)), std::uint32_t(t(1)), std::uint32_t(t(2))});
  const core::Tensor vt(v, {static_cast<int64_t>(surface.vertices.size()), 3}, core::Float32);
  const core::Tensor ft(f, {static_cast<int64_t>(surface.faces.size()), 3}, core::UInt32);
  open3d::t::geometry::RaycastingScene scene;
  scene.AddTriangles(vt, ft);
  std::vector<float> q;
  q.reserve(points.size() * 3);
  for (const auto& p : points) q.insert(q.end(), {p.x(), p.y(), p.z()});
  const core::Tensor qt(q, {static_cast<int64_t>(points.size()), 3}, core::Float32);
  const core::Tensor d = scene.ComputeDistance(qt).Contiguous();
  const float* dp = d.GetDataPtr<float>();
  return std::vector<double>(dp, dp + points.size());
}

DistanceStats Summarise(std::vector<double> d) {
  DistanceStats s;
  s.count = d.size();
  if (d.empty()) return s;
  std::sort(d.begin(), d.end());
  double sum = 0.0, sq = 0.0;
  for (double x : d) {
    sum += x;
    sq += x * x;
  }
  s.mean = sum / d.size();
  s.rms = std::sqrt(sq / d.size());
  s.median = d[d.size() / 2];
  s.p95 = d[std::min(d.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * d.size())) - 1)];
  s.max = d.back();
  return s;
}

}  // namespace er
