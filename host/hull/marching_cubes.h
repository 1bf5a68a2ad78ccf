#pragma once
// Marching cubes on the carved grid's zero level (the surface where sdf changes sign).
// Written here, with Open3D's case tables, because Open3D's only dense extractor,
// UniformTSDFVolume, wants the grid copied into one ~56-byte voxel object per cell (1.3 GB at
// 256^3) when we already hold it as 4-byte floats. Vertices and triangles come out in the same
// order and winding as UniformTSDFVolume::ExtractTriangleMesh (tests/reconstruct/
// marching_cubes_test.cpp compares the two).
#include <vector>

#include <Eigen/Core>

#include "host/hull/carve.h"

namespace er {

struct IsoSurface {
  std::vector<Eigen::Vector3d> vertices;   // metres, world frame of the grid
  std::vector<Eigen::Vector3i> triangles;
};

// Corners with sdf < 0 are inside. A vertex sits on each grid edge that crosses zero, at the
// linear interpolation of the two distances; each such edge gives one shared vertex.
IsoSurface MarchingCubes(const CarveGrid& grid);

}  // namespace er
