#include "host/align/frame_sample.h"

#include <algorithm>
#include <cmath>

#include "host/align/light_model.h"
#include "host/align/pose_param.h"

namespace er {

int ModelDims(const AlignOptions& o, bool light_known) {
  return (o.use_reflectance ? 1 : 0) + (o.use_normal ? 3 : 0) + (o.light_shading && light_known ? 1 : 0);
}

AlignOptions WithLight(const AlignOptions& o, bool light_known) {
  AlignOptions r = o;
  if (!light_known) r.light_shadows = r.light_shading = false;
  return r;
}

void BuildSample(const FrameView& view, const std::vector<int>& idx, const Pose3& cam_from_world,
                 const AlignOptions& o, int params, const PointJacobian* jac, MiSample& out) {
  const int du = ModelDims(o, view.light != nullptr), dv = view.image->channels();
  out.du = du;
  out.dv = dv;
  out.params = jac ? params : 0;
  out.Clear();
  out.u.reserve(idx.size() * du);
  out.v.reserve(idx.size() * dv);
  const Mat3 r = cam_from_world.linear();
  Eigen::Matrix<double, 3, Eigen::Dynamic> dp(3, std::max(params, 1));
  const bool shading = o.light_shading && view.light;
  const Vec3 eye = cam_from_world.inverse().translation();
  const double light_d2 = view.light ? view.light->squaredNorm() : 1.0;
  for (int i : idx) {
    const SurfacePoint& s = view.pool->points()[i];
    const Vec3 pw = s.p.cast<double>();
    const Vec3 pc = cam_from_world * pw;
    if (o.use_reflectance) out.u.push_back(s.reflectance);
    if (o.use_normal) {
      const Vec3 n = r * s.n.cast<double>();
      for (int d = 0; d < 3; ++d) out.u.push_back(static_cast<float>(n[d]));
    }
    if (shading) {
      // Points drawn with the shadow test on are lit; otherwise the shading says where they are not.
      const bool shadowed = !ShadowLight(view, o) && view.pool->InCastShadow(s, *view.light);
      out.u.push_back(static_cast<float>(
          PredictedShading(s, view.pool->has_reflectance(), *view.light, light_d2, eye, o, shadowed)));
    }
    AppendImageProperty(*view.image, view.k, pw, pc, params, jac, dp, out);
  }
}

void AppendImageProperty(const AlignImage& image, const Intrinsics& k, const Vec3& p_world, const Vec3& p_cam,
                         int params, const PointJacobian* jac, Eigen::Matrix<double, 3, Eigen::Dynamic>& dp,
                         MiSample& out) {
  const int dv = image.channels();
  float v[3], gx[3], gy[3];
  const Eigen::Vector2d px = k.Project(p_cam);
  image.Sample(px.x(), px.y(), v, jac ? gx : nullptr, jac ? gy : nullptr);
  for (int c = 0; c < dv; ++c) out.v.push_back(v[c]);
  if (!jac) return;
  (*jac)(p_world, p_cam, dp);
  const Eigen::Matrix<double, 2, Eigen::Dynamic> jpx = ProjectionJacobian(p_cam, k) * dp;
  for (int c = 0; c < dv; ++c)
    for (int q = 0; q < params; ++q) out.dv_dp.push_back(static_cast<float>(gx[c] * jpx(0, q) + gy[c] * jpx(1, q)));
}

double SpreadOf(const std::vector<float>& x, int stride, int at, int m) {
  if (m <= 0) return 0;
  double mean = 0, var = 0;
  for (int i = 0; i < m; ++i) mean += x[i * stride + at];
  mean /= m;
  for (int i = 0; i < m; ++i) var += (x[i * stride + at] - mean) * (x[i * stride + at] - mean);
  return std::sqrt(var / m);
}

std::vector<double> ImageSpread(const FrameView& view, const Pose3& cam_from_world, const AlignOptions& o,
                                int n, std::mt19937_64& rng, double* shading_std) {
  std::vector<int> idx;
  view.pool->DrawVisible(cam_from_world, view.k, o.border_px, n, rng, idx, 20 * n, ShadowLight(view, o));
  const int dv = view.image->channels();
  std::vector<double> sd(dv, 0.0);
  MiSample s;
  BuildSample(view, idx, cam_from_world, o, 0, nullptr, s);
  const int m = static_cast<int>(idx.size());
  for (int c = 0; c < dv; ++c) sd[c] = std::max(SpreadOf(s.v, dv, c, m), 0.02);
  // The shading is the last model property when the sample carries it.
  if (shading_std) *shading_std = o.light_shading && view.light ? SpreadOf(s.u, s.du, s.du - 1, m) : 0.0;
  return sd;
}

ParzenKernel MakeKernel(const SurfacePool& pool, const AlignOptions& o, const std::vector<double>& v_std,
                        const double* shading_std) {
  ParzenKernel k;
  if (o.use_reflectance) {
    const double s = o.kernel_reflectance * std::max(pool.reflectance_std(), 0.01);
    k.inv_var_u.push_back(1.0 / (s * s));
  }
  if (o.use_normal)
    for (int d = 0; d < 3; ++d) k.inv_var_u.push_back(1.0 / (o.kernel_normal * o.kernel_normal));
  if (o.light_shading && shading_std) {
    const double s = o.kernel_shading * std::max(*shading_std, 0.01);
    k.inv_var_u.push_back(1.0 / (s * s));
  }
  for (double sd : v_std) {
    const double s = o.kernel_v * sd;
    k.inv_var_v.push_back(1.0 / (s * s));
  }
  return k;
}

ParzenKernel ViewKernel(const FrameView& view, const Pose3& cam_from_world, const AlignOptions& o, int n,
                        std::mt19937_64& rng) {
  double shading_std = 0;
  const std::vector<double> v_std = ImageSpread(view, cam_from_world, o, n, rng, &shading_std);
  const bool shading = o.light_shading && view.light;
  return MakeKernel(*view.pool, o, v_std, shading ? &shading_std : nullptr);
}

}  // namespace er
