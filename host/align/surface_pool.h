#pragma once
// The model side of the mutual information: points drawn once over the mesh surface (by area)
// with their interpolated normal and reflectance, and the visibility test (in the image, facing
// the camera, not occluded: one ray per point) that the samples A and B are redrawn with.
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "common/geometry.h"
#include "common/mesh.h"
#include "common/raycast/ray_caster.h"

namespace er {

struct SurfacePoint {
  Eigen::Vector3f p;       // world frame
  Eigen::Vector3f n;       // unit normal, world frame
  float reflectance = 0;   // 0 when the mesh has none
};

class SurfacePool {
 public:
  // `mesh` must have faces and normals (and reflectance, when it is to be used); `caster` is
  // built over the same mesh and must outlive the pool.
  SurfacePool(const TriMesh& mesh, const RayCaster& caster, int points, std::uint64_t seed);

  const std::vector<SurfacePoint>& points() const { return points_; }
  const Vec3& centre() const { return centre_; }  // area-weighted centroid, world frame
  double radius() const { return radius_; }       // RMS distance of the points from the centre
  double reflectance_std() const { return reflectance_std_; }

  // True when the point projects inside the image (border_px margin), faces the camera and
  // nothing lies between it and the camera. `p_cam` receives the point in the camera frame.
  // With `shadow_light` (world frame), a point in that light's cast shadow counts as unseen.
  bool Visible(const SurfacePoint& s, const Pose3& cam_from_world, const Intrinsics& k,
               double border_px, Vec3* p_cam = nullptr, const Vec3* shadow_light = nullptr) const;
  // True when the point faces the light (world frame) and the mesh lies between them. A point
  // facing away is in its own (attached) shadow, which the normal already tells: false.
  bool InCastShadow(const SurfacePoint& s, const Vec3& light_world) const;
  bool has_reflectance() const { return has_reflectance_; }
  const RayCaster& caster() const { return caster_; }
  // Points seen more obliquely than this (cosine between the normal and the ray to the camera)
  // count as unseen; 0: every point facing the camera.
  void set_min_facing(double c) { min_facing_ = c; }

  // Appends up to `n` indices of visible points drawn at random (with replacement), trying at
  // most `max_tries` candidates.
  void DrawVisible(const Pose3& cam_from_world, const Intrinsics& k, double border_px, int n,
                   std::mt19937_64& rng, std::vector<int>& out, int max_tries,
                   const Vec3* shadow_light = nullptr) const;

 private:
  const RayCaster& caster_;
  std::vector<SurfacePoint> points_;
  Vec3 centre_ = Vec3::Zero();
  double radius_ = 0;
  double reflectance_std_ = 0;
  double min_facing_ = 0;
  bool has_reflectance_ = false;
};

}  // namespace er
