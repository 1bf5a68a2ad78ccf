#include "host/align/rim_sample.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "host/align/pose_param.h"

namespace er {

double RimSmoothing(double sigma_px, const AlignOptions& o) { return std::max(sigma_px, o.silhouette_min_sigma_px); }
double RimOffset(double sigma_px, const AlignOptions& o) {
  return std::max(o.silhouette_offset_px, RimSmoothing(sigma_px, o));
}

void DrawRimPairs(const SurfacePool& pool, const Pose3& cam_from_world, const Intrinsics& k, const AlignOptions& o,
                  double offset_px, int pairs, std::mt19937_64& rng, RimSample& out) {
  const auto& pts = pool.points();
  if (pts.empty() || pairs <= 0) return;
  std::uniform_int_distribution<int> pick(0, static_cast<int>(pts.size()) - 1);
  const Pose3 world_from_cam = cam_from_world.inverse();
  const Eigen::Vector3f eye = world_from_cam.translation().cast<float>();
  const Mat3 r = cam_from_world.linear();
  const double margin = o.border_px + offset_px;
  const float inf = std::numeric_limits<float>::infinity();
  int found = 0;
  const int tries = 40 * pairs;
  for (int t = 0; t < tries && found < pairs; ++t) {
    const SurfacePoint& s = pts[pick(rng)];
    const Vec3 pc = cam_from_world * s.p.cast<double>();
    if (pc.z() <= 1e-6) continue;
    const Vec3 dir = pc.normalized();
    const Vec3 nc = r * s.n.cast<double>();
    const double c = nc.dot(dir);
    if (std::abs(c) >= o.silhouette_rim_facing) continue;
    Vec3 m = nc - c * dir;  // the normal across the view ray: outward in the image
    if (m.norm() < 1e-9) continue;
    m.normalize();
    const double d = offset_px * pc.z() / k.fx;
    const Vec3 out_c = pc + d * m, in_c = pc - d * m;
    bool inside_image = true;
    for (const Vec3* q : {&out_c, &in_c}) {
      const Eigen::Vector2d px = k.Project(*q);
      if (q->z() <= 1e-6 || px.x() < margin || px.y() < margin || px.x() > k.width - margin ||
          px.y() > k.height - margin)
        inside_image = false;
    }
    if (!inside_image) continue;
    const Vec3 out_w = world_from_cam * out_c, in_w = world_from_cam * in_c;
    const Eigen::Vector3f dout = (out_w.cast<float>() - eye).normalized();
    const Eigen::Vector3f din = (in_w.cast<float>() - eye).normalized();
    if (pool.caster().Occluded(eye, dout, 0.0f, inf)) continue;
    if (!pool.caster().Occluded(eye, din, 0.0f, inf)) continue;
    out.points.push_back(in_w);
    out.labels.push_back(0.0f);
    out.points.push_back(out_w);
    out.labels.push_back(1.0f);
    ++found;
  }
}

void BuildRimSample(const AlignImage& image, const Intrinsics& k, const RimSample& rim, const Pose3& cam_from_world,
                    int params, const PointJacobian* jac, MiSample& out) {
  out.du = 1;
  out.dv = image.channels();
  out.params = jac ? params : 0;
  out.Clear();
  Eigen::Matrix<double, 3, Eigen::Dynamic> dp(3, std::max(params, 1));
  for (std::size_t i = 0; i < rim.points.size(); ++i) {
    out.u.push_back(rim.labels[i]);
    AppendImageProperty(image, k, rim.points[i], cam_from_world * rim.points[i], params, jac, dp, out);
  }
}

ParzenKernel RimKernel(const MiSample& s, const AlignOptions& o) {
  ParzenKernel kernel;
  constexpr double kLabelSigma = 0.25;  // labels are 0 and 1: no overlap between the classes
  kernel.inv_var_u.push_back(1.0 / (kLabelSigma * kLabelSigma));
  for (int c = 0; c < s.dv; ++c) {
    const double w = o.kernel_v * std::max(SpreadOf(s.v, s.dv, c, s.size()), 0.02);
    kernel.inv_var_v.push_back(1.0 / (w * w));
  }
  return kernel;
}

ParzenKernel RimLevelKernel(const SurfacePool& pool, const AlignImage& image, const Intrinsics& k,
                            const Pose3& cam_from_world, const AlignOptions& o, double offset_px, int pairs,
                            std::mt19937_64& rng, RimScratch& s) {
  s.a.Clear();
  DrawRimPairs(pool, cam_from_world, k, o, offset_px, 2 * pairs, rng, s.a);
  BuildRimSample(image, k, s.a, cam_from_world, 0, nullptr, s.sa);
  return RimKernel(s.sa, o);
}

bool RimGradient(const SurfacePool& pool, const AlignImage& image, const Intrinsics& k, const Pose3& cam_from_world,
                 const AlignOptions& o, double offset_px, int pairs, int params, const PointJacobian& jac,
                 const ParzenKernel& kernel, std::mt19937_64& rng, RimScratch& s, Eigen::VectorXd& grad) {
  s.a.Clear();
  s.b.Clear();
  DrawRimPairs(pool, cam_from_world, k, o, offset_px, pairs, rng, s.a);
  DrawRimPairs(pool, cam_from_world, k, o, offset_px, pairs, rng, s.b);
  if (s.a.points.size() < 16 || s.b.points.size() < 16) return false;
  BuildRimSample(image, k, s.a, cam_from_world, params, &jac, s.sa);
  BuildRimSample(image, k, s.b, cam_from_world, params, &jac, s.sb);
  ParzenMutualInformation(s.sa, s.sb, kernel, &grad);
  return true;
}

}  // namespace er
