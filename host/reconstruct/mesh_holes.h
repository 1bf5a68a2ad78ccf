#pragma once
// Closing the holes a trimmed surface has: each boundary loop gets a fan of triangles around its
// centroid, oriented like the surface around it. Written here because Open3D 0.16's FillHoles
// (VTK's filter) left some loops open on trimmed Poisson surfaces, and a closed 2-manifold is
// required downstream.
#include <cstddef>

#include "common/mesh.h"

namespace er {

struct HoleFillReport {
  std::size_t loops = 0;             // boundary loops closed
  std::size_t removed_triangles = 0; // removed first to make the boundary simple
  bool closed = false;               // every edge now has exactly two triangles
  std::size_t first_cap_face = 0;    // faces from here on are the caps
};

// Makes the boundary simple (no vertex on two boundary loops, no dangling triangles) by removing
// the offending triangles, then caps every loop. Only positions and faces are touched; other
// attributes are dropped.
HoleFillReport FillHolesWithFans(TriMesh& mesh);

// Number of edges used by exactly one face, and by more than two.
struct EdgeCounts {
  std::size_t boundary = 0;
  std::size_t non_manifold = 0;
};
EdgeCounts CountEdges(const TriMesh& mesh);

}  // namespace er
