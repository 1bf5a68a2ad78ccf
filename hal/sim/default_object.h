#pragma once
// The generated default object, so the demo needs no files: a sitting cat about 0.2 m tall,
// standing on z = 0 at the table centre (world frame, z up). It is one closed surface with a
// handle (the tail curls back into the body), ears and legs, so it occludes and shadows itself.
// Its paint is a procedural function of the 3D point: calico patches, tabby stripes, coloured
// spots, eyes and a nose.
#include <Eigen/Core>

#include "common/mesh.h"
#include "hal/sim/scene_texture.h"

namespace er::hal::sim {

// The cat as an implicit surface: negative inside, about a distance in metres near the surface.
float DefaultObjectField(const Eigen::Vector3f& p);

// Linear RGB albedo of the paint at a point on (or near) the surface, world frame.
Eigen::Vector3f DefaultObjectAlbedo(const Eigen::Vector3f& p);

// The mesh with normals, colours (albedo) and reflectance (luminance of the albedo) per vertex.
// `cell` is the polygonisation grid spacing: 2 mm gives about 45k triangles.
TriMesh MakeDefaultObjectMesh(float cell = 0.002f);

class DefaultObjectTexture final : public SurfaceTexture {
 public:
  Eigen::Vector3f AlbedoAt(int, float, float, const Eigen::Vector3f& p) const override {
    return DefaultObjectAlbedo(p);
  }
};

}  // namespace er::hal::sim
