#pragma once
// Distances from points to a triangle surface (exact point-to-triangle, Open3D's
// RaycastingScene), for scoring a reconstruction against a reference.
#include <vector>

#include <Eigen/Core>

#include "common/mesh.h"

namespace er {

struct DistanceStats {
  std::size_t count = 0;
  double mean = 0.0;
  double rms = 0.0;
  double median = 0.0;
  double p95 = 0.0;
  double max = 0.0;
};

// Unsigned distance from each point to the nearest point of the mesh's triangles.
std::vector<double> PointToSurfaceDistances(const TriMesh& surface,
                                            const std::vector<Eigen::Vector3f>& points);
DistanceStats Summarise(std::vector<double> distances);

}  // namespace er
