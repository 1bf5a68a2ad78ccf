#pragma once
// How far apart two poses put the model in the image: the RMS distance between the projections
// of the mesh vertices (MeshLab's protocol for scoring image registration), and perturbations
// of a pose sized to a chosen RMS.
#include <random>
#include <vector>

#include <Eigen/Core>

#include "common/geometry.h"

namespace er {

// Over the vertices in front of both cameras; 0 when there are none.
double RmsReprojectionPx(const std::vector<Eigen::Vector3f>& vertices, const Pose3& a, const Pose3& b,
                         const Intrinsics& k);

// `pose` moved by a random rotation about `centre_world` and a random translation (direction
// drawn at random, rotation and translation each about half the displacement) scaled so the
// RMS reprojection error is `target_px` (within 1 %).
Pose3 PerturbToRms(const std::vector<Eigen::Vector3f>& vertices, const Pose3& pose, const Intrinsics& k,
                   const Vec3& centre_world, double radius, double target_px, std::mt19937_64& rng);

}  // namespace er
