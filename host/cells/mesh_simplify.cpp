#include "host/cells/mesh_simplify.h"

#include <chrono>
#include <limits>
#include <string>

#include <open3d/geometry/TriangleMesh.h>

namespace er {
namespace {

bool Manifold(const open3d::geometry::TriangleMesh& m) {
  return !m.triangles_.empty() && m.IsEdgeManifold(true) && m.IsVertexManifold();
}

}  // namespace

Status SimplifyOptions::Check() const {
  if (triangles < 4)
    return {Code::kInvalidArgument, "triangles must be >= 4 (a tetrahedron), got " + std::to_string(triangles)};
  return {};
}

TriMesh SimplifyMesh(const TriMesh& mesh, const SimplifyOptions& o, SimplifyReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  ThrowIfError(o.Check());
  ThrowIfError(mesh.Validate("simplify input"));
  if (mesh.faces.empty()) throw Error("simplify: the mesh has no triangles", Code::kInvalidArgument);
  SimplifyReport rep;
  rep.in_triangles = mesh.faces.size();
  open3d::geometry::TriangleMesh m;
  m.vertices_.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) m.vertices_.push_back(v.cast<double>());
  m.triangles_.assign(mesh.faces.begin(), mesh.faces.end());
  rep.in_manifold = Manifold(m);
  std::shared_ptr<open3d::geometry::TriangleMesh> dec;
  if (static_cast<std::size_t>(o.triangles) >= mesh.faces.size()) {
    dec = std::make_shared<open3d::geometry::TriangleMesh>(m);  // already small enough: unchanged
  } else {
    dec = m.SimplifyQuadricDecimation(o.triangles, std::numeric_limits<double>::infinity(), 1.0);
    dec->RemoveDegenerateTriangles();
    dec->RemoveUnreferencedVertices();
  }
  rep.out_triangles = dec->triangles_.size();
  rep.out_manifold = Manifold(*dec);
  if (dec->triangles_.empty())
    throw Error("simplify: decimation to " + std::to_string(o.triangles) + " triangles left none",
                Code::kInvalidArgument);
  if (o.require_manifold && rep.in_manifold && !rep.out_manifold)
    throw Error("simplify: decimation to " + std::to_string(o.triangles) + " triangles (from " +
                    std::to_string(rep.in_triangles) +
                    ") gave a non-manifold mesh (an edge on more than two triangles or a pinched "
                    "vertex); try a larger --triangles",
                Code::kInvalidArgument);
  TriMesh out;
  out.vertices.reserve(dec->vertices_.size());
  for (const auto& v : dec->vertices_) out.vertices.push_back(v.cast<float>());
  out.faces.assign(dec->triangles_.begin(), dec->triangles_.end());
  out.ComputeNormals();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;
  return out;
}

}  // namespace er
