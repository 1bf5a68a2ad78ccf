#include "host/export/mesh_corners.h"

#include <Eigen/Geometry>

namespace er {

Eigen::Vector3f CornerNormal(const TriMesh& mesh, std::size_t f, int v) {
  const Eigen::Vector3i& F = mesh.faces[f];
  if (!mesh.normals.empty()) {
    const Eigen::Vector3f n = mesh.normals[F[v]];
    if (n.norm() > 1e-6f) return n.normalized();
  }
  const Eigen::Vector3f n = (mesh.vertices[F[1]] - mesh.vertices[F[0]]).cross(mesh.vertices[F[2]] - mesh.vertices[F[0]]);
  return n.norm() > 0 ? n.normalized() : Eigen::Vector3f(0, 0, 1);
}

MeshCorners SplitCorners(const TriMesh& mesh, const TriangleAtlas& atlas) {
  MeshCorners c;
  const std::size_t n = mesh.faces.size() * 3;
  c.positions.reserve(n);
  c.normals.reserve(n);
  c.uvs.reserve(n);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.faces[f][k];
      c.positions.push_back(mesh.vertices[v]);
      c.normals.push_back(CornerNormal(mesh, f, k));
      c.uvs.push_back(atlas.Uv(f, k));
      if (!mesh.reflectance.empty()) c.reflectance.push_back(mesh.reflectance[v]);
    }
  return c;
}

}  // namespace er
