#pragma once
// A reference ball for checking the rig's scale (etex calibrate --check): a matte light-grey
// sphere of known diameter standing on the table top, its lowest point on z = 0, its centre
// where a person set it down (a few millimetres off the axis is the honest case). It is a
// geodesic mesh fine enough that its facets stay far inside the 0.1 % the check aims at.
#include <Eigen/Core>

#include "common/mesh.h"
#include "hal/sim/scene_texture.h"

namespace er::hal::sim {

// The paint's linear albedo: light grey, so the lasers' stripes are strong on it.
constexpr float kSphereAlbedo = 0.75f;

// The ball of `diameter_m` with its centre above (x, y) = `centre_xy` (world frame) at height
// diameter / 2; normals, colours and reflectance per vertex. Its triangles' edges are at most
// `max_edge_m` long: the facets then lie within max_edge^2 / (8 r) of the true sphere.
TriMesh MakeSphereMesh(double diameter_m, const Eigen::Vector2d& centre_xy, double max_edge_m = 0.0005);

class SphereTexture final : public SurfaceTexture {
 public:
  Eigen::Vector3f AlbedoAt(int, float, float, const Eigen::Vector3f&) const override {
    return Eigen::Vector3f::Constant(kSphereAlbedo);
  }
};

}  // namespace er::hal::sim
