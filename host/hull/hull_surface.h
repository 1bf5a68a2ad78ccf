#pragma once
// The carved grid's zero level as a triangle mesh: marching cubes (marching_cubes.h), stray pieces
// dropped, Taubin smoothing, quadric decimation, outward normals.
#include "common/mesh.h"
#include "host/hull/carve.h"

namespace er {

struct HullSurfaceOptions {
  int smooth_iterations = 10;  // Taubin passes (lambda 0.5, mu -0.53); 0 = none
  int triangles = 20000;       // decimation target; 0 keeps every marching-cubes triangle
  double min_piece = 0.05;     // pieces with fewer triangles than this fraction of the largest are dropped

  Status Check() const;
};

// Throws when the grid holds no surface.
TriMesh HullSurface(const CarveGrid& grid, const HullSurfaceOptions& o);

}  // namespace er
