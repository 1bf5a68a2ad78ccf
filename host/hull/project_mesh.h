#pragma once
// A mesh's silhouette in a view, by rasterising its projected triangles (OpenCV, sub-pixel
// vertices): what the hull looks like from each camera, to score against the view's silhouette.
#include "common/geometry.h"
#include "common/mesh.h"
#include "host/hull/silhouette.h"

namespace er {

// Triangles with a vertex behind the camera are skipped.
Mask ProjectMeshSilhouette(const TriMesh& mesh, const Pose3& cam_from_world, const Intrinsics& k);

// Fraction of `points` inside the closed mesh (ray parity, Embree) or within `tolerance` of its
// surface (Open3D's RaycastingScene distances).
double FractionInsideOrNear(const TriMesh& closed, const std::vector<Eigen::Vector3f>& points,
                            double tolerance);

}  // namespace er
