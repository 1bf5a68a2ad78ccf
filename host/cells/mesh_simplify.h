#pragma once
// A coarser mesh for the appearance model: quadric edge collapse (Open3D, the call
// host/reconstruct/surface.cpp makes). Fewer, larger triangles give fewer, larger cells, whose
// eigenspaces share more of their cost (V, the per-column headers) over more texels; flat
// triangles stray further from the surface, which costs some error (docs/cells.md).
#include <cstddef>

#include "common/mesh.h"
#include "common/status.h"

namespace er {

struct SimplifyOptions {
  // Target triangle count; the result has at most this many (quadric collapse may stop short
  // of it only on meshes that cannot be reduced further). At least 4 (a tetrahedron).
  int triangles = 8000;
  // Refuse a result whose edges or vertex fans are not manifold when the input's were (the
  // collapse can pinch the surface; a larger target usually avoids it).
  bool require_manifold = true;

  Status Check() const;
};

struct SimplifyReport {
  std::size_t in_triangles = 0;
  std::size_t out_triangles = 0;
  bool in_manifold = false;   // edge- and vertex-manifold (boundary edges allowed)
  bool out_manifold = false;
  double seconds = 0.0;
};

// Positions and faces only: per-vertex normals are recomputed from the faces, the other
// attributes (reflectance, colour, uv) are dropped. Throws er::Error on bad options or input,
// or on a non-manifold result (with require_manifold).
TriMesh SimplifyMesh(const TriMesh& mesh, const SimplifyOptions& options, SimplifyReport* report = nullptr);

}  // namespace er
