#include "host/hull/project_mesh.h"

#include <cmath>
#include <limits>
#include <memory>

#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/RaycastingScene.h>
#include <opencv2/imgproc.hpp>

#include "common/raycast/ray_caster.h"

namespace er {

Mask ProjectMeshSilhouette(const TriMesh& mesh, const Pose3& cam_from_world, const Intrinsics& k) {
  constexpr int kShift = 4;  // fractional bits of the vertex coordinates
  cv::Mat img = cv::Mat::zeros(k.height, k.width, CV_8U);
  std::vector<cv::Point> px(mesh.vertices.size());
  std::vector<bool> front(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vec3 c = cam_from_world * mesh.vertices[i].cast<double>();
    front[i] = c.z() > 1e-9;
    if (!front[i]) continue;
    const Eigen::Vector2d uv = k.Project(c);
    // OpenCV puts pixel centres at integers, ours at +0.5.
    px[i] = cv::Point(int(std::lround((uv.x() - 0.5) * (1 << kShift))), int(std::lround((uv.y() - 0.5) * (1 << kShift))));
  }
  for (const auto& f : mesh.faces) {
    if (!front[f(0)] || !front[f(1)] || !front[f(2)]) continue;
    const cv::Point tri[3] = {px[f(0)], px[f(1)], px[f(2)]};
    cv::fillConvexPoly(img, tri, 3, cv::Scalar(1), cv::LINE_8, kShift);
  }
  Mask m;
  m.width = k.width;
  m.height = k.height;
  m.data.assign(img.datastart, img.dataend);
  return m;
}

double FractionInsideOrNear(const TriMesh& closed, const std::vector<Eigen::Vector3f>& points,
                            double tolerance) {
  if (closed.faces.empty()) throw Error("containment test against a mesh without faces");
  if (points.empty()) return 1.0;
  namespace core = open3d::core;
  std::vector<float> v;
  for (const auto& p : closed.vertices) v.insert(v.end(), {p.x(), p.y(), p.z()});
  std::vector<std::uint32_t> f;
  for (const auto& t : closed.faces) f.insert(f.end(), {std::uint32_t(t(0)), std::uint32_t(t(1)), std::uint32_t(t(2))});
  open3d::t::geometry::RaycastingScene scene;
  scene.AddTriangles(core::Tensor(v, {int64_t(closed.vertices.size()), 3}, core::Float32),
                     core::Tensor(f, {int64_t(closed.faces.size()), 3}, core::UInt32));
  std::vector<float> q;
  for (const auto& p : points) q.insert(q.end(), {p.x(), p.y(), p.z()});
  const core::Tensor d =
      scene.ComputeDistance(core::Tensor(q, {int64_t(points.size()), 3}, core::Float32)).Contiguous();
  const float* dp = d.GetDataPtr<float>();
  // Inside by ray parity through Embree: Open3D 0.16's ComputeOccupancy (and so the sign of its
  // ComputeSignedDistance) reports nothing inside in Debian's build.
  std::unique_ptr<RayCaster> caster;
  ThrowIfError(RayCaster::Create(closed, caster));
  const Eigen::Vector3f dir = Eigen::Vector3f(0.5773, 0.5774, 0.5775).normalized();
  std::size_t ok = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (dp[i] <= tolerance) {
      ++ok;
      continue;
    }
    int crossings = 0;
    float t0 = 0;
    for (int n = 0; n < 10000; ++n) {
      const RayHit h = caster->Intersect(points[i], dir, t0, std::numeric_limits<float>::infinity());
      if (!h.hit) break;
      ++crossings;
      t0 = h.t + 1e-6f;
    }
    ok += crossings % 2 == 1;
  }
  return double(ok) / double(points.size());
}

}  // namespace er
