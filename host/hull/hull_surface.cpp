#include "host/hull/hull_surface.h"

#include <algorithm>
#include <memory>

#include <open3d/geometry/TriangleMesh.h>
#include <open3d/utility/Logging.h>

#include "host/hull/marching_cubes.h"

namespace er {

Status HullSurfaceOptions::Check() const {
  if (smooth_iterations < 0 || smooth_iterations > 1000)
    return {Code::kInvalidArgument, "smooth_iterations must be in [0, 1000]"};
  if (triangles < 0) return {Code::kInvalidArgument, "triangles must be >= 0"};
  if (triangles > 0 && triangles < 4) return {Code::kInvalidArgument, "triangles must be 0 or >= 4"};
  if (!(min_piece >= 0 && min_piece <= 1)) return {Code::kInvalidArgument, "min_piece must be in [0, 1]"};
  return Status::Ok();
}

namespace {

using Mesh = open3d::geometry::TriangleMesh;

void DropSmallPieces(Mesh& m, double min_piece) {
  auto [cluster_of, sizes, areas] = m.ClusterConnectedTriangles();
  if (sizes.size() <= 1) return;
  const std::size_t largest = *std::max_element(sizes.begin(), sizes.end());
  std::vector<bool> drop(m.triangles_.size());
  for (std::size_t i = 0; i < drop.size(); ++i) drop[i] = sizes[cluster_of[i]] < min_piece * double(largest);
  m.RemoveTrianglesByMask(drop);
  m.RemoveUnreferencedVertices();
}

// Signed volume by the divergence theorem: > 0 when the faces wind outward.
double SignedVolume(const Mesh& m) {
  double v = 0;
  for (const auto& t : m.triangles_)
    v += m.vertices_[t(0)].dot(m.vertices_[t(1)].cross(m.vertices_[t(2)])) / 6.0;
  return v;
}

}  // namespace

TriMesh HullSurface(const CarveGrid& g, const HullSurfaceOptions& o) {
  ThrowIfError(o.Check());
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Warning);
  IsoSurface iso = MarchingCubes(g);
  if (iso.triangles.empty()) throw Error("the hull is empty: no voxel is inside every silhouette");
  auto mesh = std::make_shared<Mesh>(std::move(iso.vertices), std::move(iso.triangles));
  mesh->RemoveDuplicatedVertices();
  mesh->RemoveDegenerateTriangles();
  DropSmallPieces(*mesh, o.min_piece);
  if (o.smooth_iterations > 0) mesh = mesh->FilterSmoothTaubin(o.smooth_iterations, 0.5, -0.53);
  if (o.triangles > 0 && mesh->triangles_.size() > static_cast<std::size_t>(o.triangles)) {
    mesh = mesh->SimplifyQuadricDecimation(o.triangles, std::numeric_limits<double>::infinity(), 1.0);
    mesh->RemoveDegenerateTriangles();
    mesh->RemoveUnreferencedVertices();
  }
  if (SignedVolume(*mesh) < 0)
    for (auto& t : mesh->triangles_) std::swap(t(1), t(2));
  TriMesh out;
  out.vertices.reserve(mesh->vertices_.size());
  for (const auto& v : mesh->vertices_) out.vertices.push_back(v.cast<float>());
  out.faces.assign(mesh->triangles_.begin(), mesh->triangles_.end());
  out.ComputeNormals();
  return out;
}

}  // namespace er
