#pragma once
// The light a line laser adds to a surface point: a point source fanning a thin sheet, whose
// irradiance across the sheet is a Gaussian of the point's distance to the laser's plane, falls
// with the cosine of incidence and with 1/range (a fan spreads in one direction), and reaches
// only what the source sees (a shadow ray toward it).
#include <vector>

#include <Eigen/Core>

#include "common/geometry.h"
#include "common/raycast/ray_caster.h"
#include "hal/sim/scene.h"

namespace er::hal::sim {

// A laser placed in the world (object) frame at one table angle.
struct LitLaser {
  Eigen::Vector3f origin;
  Eigen::Vector3f normal;       // unit; plane normal.X + d = 0
  float d = 0;
  float power = 0;
  float ref_range = 1;          // the range at which `power` is given (|origin_table|)
  float inv_two_sigma2 = 0;
  float reach = 0;              // beyond this distance to the plane the sheet adds nothing
  Eigen::Vector3f colour;
};

std::vector<LitLaser> PlaceLasers(const std::vector<SceneLaser>& lasers, const Pose3& world_from_table);

// Linear RGB the lasers add at surface point `p` of albedo `albedo`, shading normal `n` and
// geometric normal `ng` (both facing the viewer). `surface_eps` offsets the shadow ray;
// `caster` null: nothing occludes.
Eigen::Vector3f LaserLight(const er::RayCaster* caster, const std::vector<LitLaser>& lasers,
                           const Eigen::Vector3f& p, const Eigen::Vector3f& n,
                           const Eigen::Vector3f& ng, const Eigen::Vector3f& albedo,
                           float surface_eps);

}  // namespace er::hal::sim
