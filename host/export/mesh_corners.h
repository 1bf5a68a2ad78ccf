#pragma once
// A mesh's triangles as the texture formats need them: every corner its own vertex (its
// texture coordinates belong to its triangle's tile), with the vertex's unit normal and
// reflectance.
#include <vector>

#include <Eigen/Core>

#include "common/mesh.h"
#include "host/export/triangle_atlas.h"

namespace er {

struct MeshCorners {
  std::vector<Eigen::Vector3f> positions;  // 3 per face, face order
  std::vector<Eigen::Vector3f> normals;    // unit: the vertex normal, else the face's
  std::vector<Eigen::Vector2f> uvs;        // the atlas's (v down)
  std::vector<float> reflectance;          // empty when the mesh has none
};

MeshCorners SplitCorners(const TriMesh& mesh, const TriangleAtlas& atlas);

// Unit normal of vertex v of `mesh`, or of face f when the vertex has none.
Eigen::Vector3f CornerNormal(const TriMesh& mesh, std::size_t f, int v);

}  // namespace er
