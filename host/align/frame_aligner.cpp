#include "host/align/frame_aligner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

#include "common/log.h"
#include "common/status.h"
#include "host/align/coarse_search.h"
#include "host/align/frame_sample.h"
#include "host/align/histogram_mi.h"
#include "host/align/nelder_mead.h"
#include "host/align/pose_param.h"
#include "host/align/rim_sample.h"

namespace er {

bool PoseFinite(const Pose3& p) { return p.matrix().allFinite(); }

int CountVisible(const SurfacePool& pool, const Pose3& cam_from_world, const Intrinsics& k,
                 const AlignOptions& o, int tries, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<int> idx;
  pool.DrawVisible(cam_from_world, k, o.border_px, tries, rng, idx, tries);
  return static_cast<int>(idx.size());
}

ParzenKernel ReportKernel(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                          const Pose3& cam_from_world, const AlignOptions& o, std::uint64_t seed,
                          const Vec3* light) {
  image.SetSmoothing(o.smoothing_px.back());
  std::mt19937_64 rng(seed ^ 0x5eed5eedull);
  return ViewKernel({&pool, &image, k, light}, cam_from_world, o, o.report_samples, rng);
}

double ReportMutualInformation(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                               const Pose3& cam_from_world, const AlignOptions& o, std::uint64_t seed,
                               const ParzenKernel& kernel, const Vec3* light) {
  image.SetSmoothing(o.smoothing_px.back());
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ull);
  const FrameView view{&pool, &image, k, light};
  std::vector<int> ia, ib;
  const Vec3* shadow = ShadowLight(view, o);
  pool.DrawVisible(cam_from_world, k, o.border_px, o.report_samples, rng, ia, 20 * o.report_samples, shadow);
  pool.DrawVisible(cam_from_world, k, o.border_px, o.report_samples, rng, ib, 20 * o.report_samples, shadow);
  MiSample a, b;
  BuildSample(view, ia, cam_from_world, o, 0, nullptr, a);
  BuildSample(view, ib, cam_from_world, o, 0, nullptr, b);
  if (o.estimator == AlignEstimator::kParzen) return ParzenMutualInformation(a, b, kernel);
  JointHistogram h(o.histogram_bins, 0.0f, 1.0f);
  const int du = a.du, dv = a.dv;
  for (const MiSample* s : {&a, &b})
    for (int i = 0; i < s->size(); ++i) h.Add(s->u[i * du], s->v[i * dv]);
  return h.MutualInformation();
}

AlignResult AlignFrameParzen(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                             const Pose3& initial, const AlignOptions& o, std::uint64_t seed,
                             const Vec3* light_world) {
  std::mt19937_64 rng(seed);
  const FrameView view{&pool, &image, k, light_world};
  const Vec3* shadow = ShadowLight(view, o);
  AlignResult res;
  Pose3 pose = initial;
  std::vector<int> ia, ib;
  MiSample sa, sb;
  Eigen::VectorXd g, g_rim;
  // The silhouette term reads the image's object mask, smoothed across the outline.
  std::unique_ptr<AlignImage> rim_image;
  if (o.UseSilhouette()) {
    rim_image = std::make_unique<AlignImage>(image.MaskImage(o.silhouette_level));
    if (rim_image->width() == 0) rim_image.reset();  // no background: no outline to read
  }
  RimScratch rim;
  const int levels = static_cast<int>(o.smoothing_px.size());
  constexpr int kWindow = 20;
  constexpr double kBeta2 = 0.9;
  for (int l = 0; l < levels; ++l) {
    const double sigma = o.smoothing_px[l];
    const double scale = std::max(sigma, 1.0);
    image.SetSmoothing(sigma, sigma <= o.sharp_silhouette_px);
    const ParzenKernel kernel = ViewKernel(view, pose, o, 400, rng);
    const double rim_offset = RimOffset(sigma, o);
    ParzenKernel rim_kernel;
    if (rim_image) {
      rim_image->SetSmoothing(RimSmoothing(sigma, o), false);
      rim_kernel = RimLevelKernel(pool, *rim_image, k, pose, o, rim_offset, o.silhouette_pairs, rng, rim);
    }
    const Pose3 level_ref = pose;
    const Vec3 ref_centre = pose * pool.centre();
    const PixelScales ps = ScalesFor(ref_centre.z(), pool.radius(), k);
    Vec3 centre_cam = ref_centre;
    const PointJacobian jac = [&](const Vec3&, const Vec3& pc, Eigen::Matrix<double, 3, Eigen::Dynamic>& j) {
      LocalJacobian(pc, centre_cam, ps, j, 0);
    };
    Vec6 m = Vec6::Zero();
    double s2 = 0, mu_t = 1, b2_t = 1;
    std::vector<Vec6> path;  // the pose after each step, relative to the level's start
    const int n = o.iterations[l];
    bool converged = false;
    for (int it = 0; it < n; ++it) {
      centre_cam = pose * pool.centre();
      ia.clear();
      ib.clear();
      // Both samples are redrawn from what is visible at the current pose, every step.
      pool.DrawVisible(pose, k, o.border_px, o.samples_a, rng, ia, 20 * o.samples_a, shadow);
      pool.DrawVisible(pose, k, o.border_px, o.samples_b, rng, ib, 20 * o.samples_b, shadow);
      if (static_cast<int>(std::min(ia.size(), ib.size())) < 8) break;  // lost the model
      BuildSample(view, ia, pose, o, 6, &jac, sa);
      BuildSample(view, ib, pose, o, 6, &jac, sb);
      ParzenMutualInformation(sa, sb, kernel, &g);
      if (rim_image && RimGradient(pool, *rim_image, k, pose, o, rim_offset, o.silhouette_pairs, 6, jac, rim_kernel,
                                   rng, rim, g_rim))
        g += o.silhouette_weight * g_rim;
      ++res.iterations;
      // T <- T + lambda dI/dT; lambda follows the schedule and is divided by the running RMS of
      // the gradient so that it is in pixels whatever the kernel widths make |dI/dT|.
      m = o.momentum * m + (1 - o.momentum) * g.head<6>();
      s2 = kBeta2 * s2 + (1 - kBeta2) * g.squaredNorm();
      mu_t *= o.momentum;
      b2_t *= kBeta2;
      const double rms = std::sqrt(s2 / (1 - b2_t));
      if (!(rms > 0)) continue;
      const double lambda = o.step_px * scale * (1 - (1 - o.step_decay) * it / std::max(n - 1, 1));
      const Vec6 step = lambda * (m / (1 - mu_t)) / rms;
      pose = ApplyLocal(pose, centre_cam, step, ps);
      if (!PoseFinite(pose)) throw Error("alignment diverged: the pose is no longer finite", Code::kFault);
      path.push_back(LocalLog(pose, level_ref, ref_centre, ps));
      const int sz = static_cast<int>(path.size());
      if (it + 1 >= o.min_level_iterations && sz > kWindow) {
        const double drift = (path[sz - 1] - path[sz - 1 - kWindow]).norm() / kWindow;
        if (drift < o.converged_px * scale) {
          converged = true;
          break;
        }
      }
    }
    if (l == levels - 1) {
      res.converged = converged;
      // The stochastic steps jitter about the optimum: average the last part of the finest level.
      const int sz = static_cast<int>(path.size());
      const int count = static_cast<int>(sz * o.average_fraction);
      if (count >= 2) {
        Vec6 mean = Vec6::Zero();
        for (int i = sz - count; i < sz; ++i) mean += path[i];
        pose = ApplyLocal(level_ref, ref_centre, mean / count, ps);
      }
    }
  }
  res.cam_from_world = pose;
  return res;
}

AlignResult AlignFrameHistogram(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                                const Pose3& initial, const AlignOptions& o, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  AlignResult res;
  Pose3 pose = initial;
  JointHistogram hist(o.histogram_bins, 0.0f, 1.0f);
  std::vector<int> idx;
  const auto& pts = pool.points();
  for (std::size_t l = 0; l < o.smoothing_px.size(); ++l) {
    const double sigma = o.smoothing_px[l];
    const double scale = std::max(sigma, 1.0);
    image.SetSmoothing(sigma, sigma <= o.sharp_silhouette_px);
    // Simplex runs per level, each restarted smaller from the last one's best (restarts get the
    // simplex out of collapsed corners); the point set (and so visibility) is redrawn for each,
    // fixed within it so the search sees one function.
    constexpr int kRuns = 4;
    for (int run = 0; run < kRuns; ++run) {
      idx.clear();
      pool.DrawVisible(pose, k, o.border_px, o.histogram_samples, rng, idx, 20 * o.histogram_samples);
      if (idx.size() < 8) break;
      const Vec3 centre_cam = pose * pool.centre();
      const PixelScales ps = ScalesFor(centre_cam.z(), pool.radius(), k);
      auto f = [&](const Eigen::VectorXd& x) {
        const Pose3 p = ApplyLocal(pose, centre_cam, Vec6(x), ps);
        hist.Clear();
        float v[3];
        for (int i : idx) {
          const Vec3 pc = p * pts[i].p.cast<double>();
          if (pc.z() <= 1e-6) continue;
          const Eigen::Vector2d px = k.Project(pc);
          // Off the image reads as background, like the black around the object.
          if (px.x() < 0 || px.y() < 0 || px.x() > k.width || px.y() > k.height) v[0] = 0;
          else image.Sample(px.x(), px.y(), v);
          hist.Add(pts[i].reflectance, v[0]);
        }
        return hist.MutualInformation();
      };
      const double step = o.nm_initial_px * scale * std::pow(0.6, run);
      const NelderMeadResult r =
          NelderMeadMaximise(f, Eigen::VectorXd::Zero(6), step, o.nm_max_evals / kRuns, 0.01 * scale, 1e-7);
      res.iterations += r.evaluations;
      pose = ApplyLocal(pose, centre_cam, Vec6(r.x), ps);
      if (!PoseFinite(pose)) throw Error("alignment diverged: the pose is no longer finite", Code::kFault);
      res.converged = r.evaluations < o.nm_max_evals / kRuns;
    }
  }
  res.cam_from_world = pose;
  return res;
}

AlignResult AlignFrame(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                       const Pose3& initial, const AlignOptions& o_in, std::uint64_t seed,
                       const Vec3* light_world) {
  if (!PoseFinite(initial)) throw Error("the initial pose is not finite", Code::kInvalidArgument);
  const AlignOptions o = WithLight(o_in, light_world && o_in.estimator == AlignEstimator::kParzen);
  if (ModelDims(o, light_world != nullptr) == 0)
    throw Error("no model property left: the light's shading needs a light the calibration records "
                "(calibration.json $.lights) for the frame's light id", Code::kInvalidArgument);
  const Vec3* light = UsedLight(o, light_world);
  const auto t0 = std::chrono::steady_clock::now();
  const ParzenKernel report = ReportKernel(pool, image, k, initial, o, seed, light);
  const double before = ReportMutualInformation(pool, image, k, initial, o, seed, report, light);
  Pose3 start = initial;
  AlignOptions local = o;
  if (o.coarse_search) {
    const CoarseFrame frame(pool, image, k, o);
    const Vec3 c = initial * pool.centre();
    const PixelScales ps = ScalesFor(c.z(), pool.radius(), k);
    const CoarseResult cr = CoarseSearch(
        [&](const Vec6& th, int l) { return frame.Score(ApplyLocal(initial, c, th, ps), l); }, frame.levels(), o);
    start = ApplyLocal(initial, c, cr.theta, ps);
    if (!PoseFinite(start)) throw Error("alignment diverged: the pose is no longer finite", Code::kFault);
    local.smoothing_px.erase(local.smoothing_px.begin(), local.smoothing_px.begin() + o.coarse_then_level);
    local.iterations.erase(local.iterations.begin(), local.iterations.begin() + o.coarse_then_level);
  }
  AlignResult r = o.estimator == AlignEstimator::kParzen ? AlignFrameParzen(pool, image, k, start, local, seed, light)
                                                         : AlignFrameHistogram(pool, image, k, start, local, seed);
  r.mi_before = before;
  r.mi_after = ReportMutualInformation(pool, image, k, r.cam_from_world, o, seed, report, light);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace er
