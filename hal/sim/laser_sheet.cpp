#ifdef ER_HAVE_EMBREE
#include "hal/sim/laser_sheet.h"

#include <cmath>

namespace er::hal::sim {

using V3 = Eigen::Vector3f;

std::vector<LitLaser> PlaceLasers(const std::vector<SceneLaser>& lasers, const Pose3& world_from_table) {
  std::vector<LitLaser> out;
  for (const SceneLaser& l : lasers) {
    LitLaser w;
    const Vec3 origin = world_from_table * l.origin_table;
    const Vec3 normal = world_from_table.linear() * l.normal_table;
    w.origin = origin.cast<float>();
    w.normal = normal.cast<float>();
    // The plane through the placed origin (the config checked that it contains the origin).
    w.d = static_cast<float>(-normal.dot(origin));
    w.power = static_cast<float>(l.power);
    w.ref_range = static_cast<float>(std::max(1e-3, l.origin_table.norm()));
    w.inv_two_sigma2 = static_cast<float>(1.0 / (2.0 * l.sigma_m * l.sigma_m));
    w.reach = static_cast<float>(5.0 * l.sigma_m);  // exp(-12.5): nothing on the 8-bit scale
    w.colour = l.colour.cast<float>();
    out.push_back(w);
  }
  return out;
}

V3 LaserLight(const er::RayCaster* caster, const std::vector<LitLaser>& lasers, const V3& p, const V3& n,
              const V3& ng, const V3& albedo, float surface_eps) {
  V3 c = V3::Zero();
  for (const LitLaser& l : lasers) {
    const float dist = l.normal.dot(p) + l.d;
    if (std::fabs(dist) > l.reach) continue;
    V3 to = l.origin - p;
    const float range = to.norm();
    if (range <= 0) continue;
    to /= range;
    const float cos_in = n.dot(to);
    if (cos_in <= 0 || ng.dot(to) <= 0) continue;
    if (caster && caster->Occluded(p + surface_eps * ng, to, 0, range)) continue;
    const float e = l.power * std::exp(-dist * dist * l.inv_two_sigma2) * cos_in * l.ref_range / range;
    c += e * albedo.cwiseProduct(l.colour);
  }
  return c;
}

}  // namespace er::hal::sim
#endif  // ER_HAVE_EMBREE
