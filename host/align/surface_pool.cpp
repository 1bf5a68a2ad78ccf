#include "host/align/surface_pool.h"

#include <algorithm>
#include <cmath>

namespace er {

SurfacePool::SurfacePool(const TriMesh& mesh, const RayCaster& caster, int points, std::uint64_t seed)
    : caster_(caster) {
  std::vector<double> cdf;
  cdf.reserve(mesh.faces.size());
  double total = 0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3f& a = mesh.vertices[f[0]];
    total += 0.5 * (mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a).norm();
    cdf.push_back(total);
  }
  if (total <= 0) return;
  const bool has_refl = !mesh.reflectance.empty();
  has_reflectance_ = has_refl;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  points_.reserve(points);
  for (int i = 0; i < points; ++i) {
    const double r = uni(rng) * total;
    const std::size_t fi = std::min<std::size_t>(
        std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin(), cdf.size() - 1);
    const Eigen::Vector3i& f = mesh.faces[fi];
    double s = uni(rng), t = uni(rng);
    if (s + t > 1) s = 1 - s, t = 1 - t;
    const float w0 = static_cast<float>(1 - s - t), w1 = static_cast<float>(s), w2 = static_cast<float>(t);
    SurfacePoint sp;
    sp.p = w0 * mesh.vertices[f[0]] + w1 * mesh.vertices[f[1]] + w2 * mesh.vertices[f[2]];
    Eigen::Vector3f n = w0 * mesh.normals[f[0]] + w1 * mesh.normals[f[1]] + w2 * mesh.normals[f[2]];
    if (n.norm() < 1e-12f) {
      n = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    }
    sp.n = n.normalized();
    if (has_refl)
      sp.reflectance = w0 * mesh.reflectance[f[0]] + w1 * mesh.reflectance[f[1]] + w2 * mesh.reflectance[f[2]];
    points_.push_back(sp);
  }
  double mean_r = 0;
  for (const SurfacePoint& p : points_) centre_ += p.p.cast<double>(), mean_r += p.reflectance;
  centre_ /= points_.size();
  mean_r /= points_.size();
  double var_r = 0;
  for (const SurfacePoint& p : points_) {
    radius_ += (p.p.cast<double>() - centre_).squaredNorm();
    var_r += (p.reflectance - mean_r) * (p.reflectance - mean_r);
  }
  radius_ = std::sqrt(radius_ / points_.size());
  reflectance_std_ = std::sqrt(var_r / points_.size());
}

bool SurfacePool::InCastShadow(const SurfacePoint& s, const Vec3& light_world) const {
  const Vec3 p = s.p.cast<double>(), n = s.n.cast<double>();
  Vec3 to = light_world - p;
  const double dist = to.norm();
  to /= dist;
  if (n.dot(to) <= 0) return false;
  // Off the surface along the normal, so that the point's own triangle is no blocker.
  const double eps = std::max(1e-4, 1e-3 * radius_);
  const Vec3 org = p + eps * n;
  return caster_.Occluded(org.cast<float>(), to.cast<float>(), 0.0f, static_cast<float>(dist));
}

bool SurfacePool::Visible(const SurfacePoint& s, const Pose3& cam_from_world, const Intrinsics& k,
                          double border_px, Vec3* p_cam, const Vec3* shadow_light) const {
  const Vec3 pw = s.p.cast<double>();
  const Vec3 pc = cam_from_world * pw;
  if (p_cam) *p_cam = pc;
  if (pc.z() <= 1e-6) return false;
  const Eigen::Vector2d px = k.Project(pc);
  if (px.x() < border_px || px.y() < border_px || px.x() > k.width - border_px ||
      px.y() > k.height - border_px)
    return false;
  // Facing the camera: the normal (camera frame) against the ray to the point.
  const Vec3 nc = cam_from_world.linear() * s.n.cast<double>();
  if (nc.dot(pc) >= -min_facing_ * pc.norm()) return false;
  const Vec3 eye = cam_from_world.inverse() * Vec3::Zero();
  const Vec3 d = pw - eye;
  const double dist = d.norm();
  // Stop short of the point itself so that its own triangle does not count as a blocker.
  const double tfar = dist - std::max(2e-4, 1e-3 * dist);
  if (tfar > 0 && caster_.Occluded(eye.cast<float>(), (d / dist).cast<float>(), 0.0f, static_cast<float>(tfar)))
    return false;
  return !shadow_light || !InCastShadow(s, *shadow_light);
}

void SurfacePool::DrawVisible(const Pose3& cam_from_world, const Intrinsics& k, double border_px, int n,
                              std::mt19937_64& rng, std::vector<int>& out, int max_tries,
                              const Vec3* shadow_light) const {
  if (points_.empty()) return;
  std::uniform_int_distribution<int> pick(0, static_cast<int>(points_.size()) - 1);
  int found = 0;
  for (int t = 0; t < max_tries && found < n; ++t) {
    const int i = pick(rng);
    if (Visible(points_[i], cam_from_world, k, border_px, nullptr, shadow_light)) {
      out.push_back(i);
      ++found;
    }
  }
}

}  // namespace er
