#include "host/align/rig_aligner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "common/status.h"
#include "host/align/coarse_search.h"
#include "host/align/frame_sample.h"
#include "host/align/histogram_mi.h"
#include "host/align/light_model.h"
#include "host/align/nelder_mead.h"
#include "host/align/pose_param.h"
#include "host/align/rim_sample.h"

namespace er {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// The model centre moved onto the table axis: a point every frame's camera sees at the same
// place, so the camera's rotation centre is shared by all frames.
Vec3 AxisCentre(const SurfacePool& pool, const RigState& s) {
  Vec3 c = s.axis_from_world * pool.centre();
  c.x() = 0;
  c.y() = 0;
  return c;
}

// axis_from_world moved by a tilt about x and y (about `centre`, axis frame) and an offset
// along x and y, the four components of `d` in pixel units.
Pose3 MoveAxis(const Pose3& axis_from_world, const Vec3& centre, const Eigen::Vector4d& d, const PixelScales& ps) {
  const Vec3 w(d[0] * ps.rot, d[1] * ps.rot, 0);
  Pose3 l = Pose3::Identity();
  if (w.norm() > 0) l.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  l.translation() = centre + Vec3(d[2] * ps.trans_xy, d[3] * ps.trans_xy, 0) - l.linear() * centre;
  return l * axis_from_world;
}

void CheckFinite(const RigState& s) {
  bool ok = s.cam_from_table.matrix().allFinite() && s.axis_from_world.matrix().allFinite();
  for (double a : s.angle_deg) ok = ok && std::isfinite(a);
  if (!ok) throw Error("rig alignment diverged: the rig state is no longer finite", Code::kFault);
}

// The frame's light in the world at the state's table pose (zero when unknown: see UsedLight).
Vec3 FrameLight(const RigFrame& frame, const RigState& st, std::size_t f) {
  return frame.light_table ? LightInWorld(*frame.light_table, st.TableFromWorldAt(f)) : Vec3::Zero();
}

// The rig's parameters as one vector, relative to a reference state (for drift and averaging).
struct RigPath {
  std::vector<Eigen::VectorXd> at;
};

RigState AlignRigParzen(const SurfacePool& pool, const std::vector<RigFrame>& frames, const RigState& initial,
                        const AlignOptions& o, std::uint64_t seed, int& iterations, bool& converged) {
  std::mt19937_64 rng(seed);
  RigState st = initial;
  const int nf = static_cast<int>(frames.size());
  const int ng = o.rig_axis ? 10 : 6;          // shared parameters
  const int np = ng + (o.rig_angles ? 1 : 0);  // per-sample Jacobian columns
  std::vector<int> ia, ib;
  MiSample sa, sb;
  Eigen::VectorXd g, g_rim;
  constexpr int kWindow = 20;
  constexpr double kBeta2 = 0.9;
  // The silhouette term: each frame's object mask (width 0: the frame has no background), and as
  // many pairs per frame as the properties' sample has points.
  std::vector<AlignImage> rim_images;
  if (o.UseSilhouette())
    for (const RigFrame& fr : frames) rim_images.push_back(fr.image->MaskImage(o.silhouette_level));
  const int rim_pairs = std::max(8, o.rig_samples / 2);
  RimScratch rim;
  for (std::size_t l = 0; l < o.smoothing_px.size(); ++l) {
    const double sigma = o.smoothing_px[l], scale = std::max(sigma, 1.0);
    const double rim_offset = RimOffset(sigma, o);
    std::vector<ParzenKernel> kernels(nf), rim_kernels(rim_images.size());
    for (int f = 0; f < nf; ++f) {
      frames[f].image->SetSmoothing(sigma, sigma <= o.sharp_silhouette_px);
      const Vec3 light = FrameLight(frames[f], st, f);
      kernels[f] = ViewKernel({&pool, frames[f].image, frames[f].k, UsedLight(o, &light)}, st.CamFromWorld(f), o, 200, rng);
      if (rim_images.empty() || rim_images[f].width() == 0) continue;
      rim_images[f].SetSmoothing(RimSmoothing(sigma, o), false);
      rim_kernels[f] =
          RimLevelKernel(pool, rim_images[f], frames[f].k, st.CamFromWorld(f), o, rim_offset, rim_pairs, rng, rim);
    }
    const RigState ref = st;
    const Vec3 ref_centre = ref.cam_from_table * AxisCentre(pool, ref);
    const PixelScales ps = ScalesFor(ref_centre.z(), pool.radius(), frames[0].k);
    Eigen::VectorXd m = Eigen::VectorXd::Zero(ng), axis_sum = Eigen::VectorXd::Zero(4);
    std::vector<double> ma(nf, 0.0), s2a(nf, 0.0);
    double s2 = 0, mu_t = 1, b2_t = 1;
    std::vector<Eigen::VectorXd> path;
    const int n = o.rig_iterations[l];
    bool level_converged = false;
    for (int it = 0; it < n; ++it) {
      const Vec3 axis_centre = AxisCentre(pool, st);
      const Vec3 centre_cam = st.cam_from_table * axis_centre;
      Eigen::VectorXd gsum = Eigen::VectorXd::Zero(ng);
      std::vector<double> ga(nf, 0.0);
      for (int f = 0; f < nf; ++f) {
        const Pose3 pose = st.CamFromWorld(f);
        const Mat3 rc = st.cam_from_table.linear();
        const Mat3 rz = TableFromWorld(st.angle_deg[f]).linear();
        const PointJacobian jac = [&](const Vec3& pw, const Vec3& pc, Eigen::Matrix<double, 3, Eigen::Dynamic>& j) {
          LocalJacobian(pc, centre_cam, ps, j, 0);
          const Vec3 pa = st.axis_from_world * pw;
          if (o.rig_axis) {
            const Mat3 mr = rc * rz;
            const Vec3 q = pa - axis_centre;
            j.col(6) = mr * Vec3::UnitX().cross(q) * ps.rot;
            j.col(7) = mr * Vec3::UnitY().cross(q) * ps.rot;
            j.col(8) = mr * Vec3::UnitX() * ps.trans_xy;
            j.col(9) = mr * Vec3::UnitY() * ps.trans_xy;
          }
          if (o.rig_angles) j.col(ng) = rc * Vec3::UnitZ().cross(rz * pa) * ps.rot;
        };
        // The light moves with the table angle (and axis) the search is solving for.
        const Vec3 light = FrameLight(frames[f], st, f);
        const FrameView view{&pool, frames[f].image, frames[f].k, UsedLight(o, &light)};
        const Vec3* shadow = ShadowLight(view, o);
        ia.clear();
        ib.clear();
        pool.DrawVisible(pose, frames[f].k, o.border_px, o.rig_samples, rng, ia, 20 * o.rig_samples, shadow);
        pool.DrawVisible(pose, frames[f].k, o.border_px, o.rig_samples, rng, ib, 20 * o.rig_samples, shadow);
        if (std::min(ia.size(), ib.size()) < 8) continue;
        BuildSample(view, ia, pose, o, np, &jac, sa);
        BuildSample(view, ib, pose, o, np, &jac, sb);
        ParzenMutualInformation(sa, sb, kernels[f], &g);
        if (!rim_images.empty() && rim_images[f].width() > 0 &&
            RimGradient(pool, rim_images[f], frames[f].k, pose, o, rim_offset, rim_pairs, np, jac, rim_kernels[f], rng,
                        rim, g_rim))
          g += o.silhouette_weight * g_rim;
        gsum += g.head(ng);
        if (o.rig_angles) ga[f] = g[ng];
      }
      ++iterations;
      const double lambda = o.rig_step_px * scale * (1 - (1 - o.step_decay) * it / std::max(n - 1, 1));
      mu_t *= o.momentum;
      b2_t *= kBeta2;
      m = o.momentum * m + (1 - o.momentum) * gsum;
      s2 = kBeta2 * s2 + (1 - kBeta2) * gsum.squaredNorm();
      const double rms = std::sqrt(s2 / (1 - b2_t));
      if (rms > 0) {
        const Eigen::VectorXd step = lambda * (m / (1 - mu_t)) / rms;
        st.cam_from_table = ApplyLocal(st.cam_from_table, centre_cam, Vec6(step.head<6>()), ps);
        if (o.rig_axis) {
          st.axis_from_world = MoveAxis(st.axis_from_world, axis_centre, step.segment<4>(6), ps);
          axis_sum += step.segment<4>(6);
        }
      }
      if (o.rig_angles) {
        std::vector<double> da(nf, 0.0);
        double mean = 0;
        for (int f = 0; f < nf; ++f) {
          ma[f] = o.momentum * ma[f] + (1 - o.momentum) * ga[f];
          s2a[f] = kBeta2 * s2a[f] + (1 - kBeta2) * ga[f] * ga[f];
          const double r = std::sqrt(s2a[f] / (1 - b2_t));
          da[f] = r > 0 ? lambda * (ma[f] / (1 - mu_t)) / r : 0.0;
          mean += da[f];
        }
        // A common angle offset is a camera rotation about the axis: leave that to the camera.
        mean /= nf;
        for (int f = 0; f < nf; ++f) st.angle_deg[f] += (da[f] - mean) * ps.rot * kRadToDeg;
      }
      CheckFinite(st);
      Eigen::VectorXd x(6 + 4 + nf);
      x.head<6>() = LocalLog(st.cam_from_table, ref.cam_from_table, ref_centre, ps);
      x.segment<4>(6) = axis_sum;
      for (int f = 0; f < nf; ++f) x[10 + f] = (st.angle_deg[f] - ref.angle_deg[f]) / (ps.rot * kRadToDeg);
      path.push_back(std::move(x));
      const int sz = static_cast<int>(path.size());
      if (it + 1 >= o.min_level_iterations && sz > kWindow) {
        const Eigen::VectorXd d = path[sz - 1] - path[sz - 1 - kWindow];
        const double drift = std::max(d.head<10>().norm(), d.tail(nf).norm() / std::sqrt(double(nf))) / kWindow;
        if (drift < o.converged_px * scale) {
          level_converged = true;
          break;
        }
      }
    }
    if (l + 1 == o.smoothing_px.size()) {
      converged = level_converged;
      const int sz = static_cast<int>(path.size());
      const int count = static_cast<int>(sz * o.average_fraction);
      if (count >= 2) {
        Eigen::VectorXd mean = Eigen::VectorXd::Zero(path[0].size());
        for (int i = sz - count; i < sz; ++i) mean += path[i];
        mean /= count;
        st = ref;
        st.cam_from_table = ApplyLocal(ref.cam_from_table, ref_centre, Vec6(mean.head<6>()), ps);
        if (o.rig_axis)
          st.axis_from_world = MoveAxis(ref.axis_from_world, AxisCentre(pool, ref), mean.segment<4>(6), ps);
        for (int f = 0; f < nf; ++f) st.angle_deg[f] = ref.angle_deg[f] + mean[10 + f] * ps.rot * kRadToDeg;
      }
    }
  }
  return st;
}

// Summed histogram MI over the frames, each on its own fixed point set.
double RigHistogramMi(const SurfacePool& pool, const std::vector<RigFrame>& frames, const RigState& s,
                      const std::vector<std::vector<int>>& idx, JointHistogram& h, int only = -1) {
  double sum = 0;
  const auto& pts = pool.points();
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) {
    if (only >= 0 && f != only) continue;
    const Pose3 pose = s.CamFromWorld(f);
    const Intrinsics& k = frames[f].k;
    h.Clear();
    float v[3];
    for (int i : idx[f]) {
      const Vec3 pc = pose * pts[i].p.cast<double>();
      if (pc.z() <= 1e-6) continue;
      const Eigen::Vector2d px = k.Project(pc);
      if (px.x() < 0 || px.y() < 0 || px.x() > k.width || px.y() > k.height) v[0] = 0;
      else frames[f].image->Sample(px.x(), px.y(), v);
      h.Add(pts[i].reflectance, v[0]);
    }
    sum += h.MutualInformation();
  }
  return sum;
}

RigState AlignRigHistogram(const SurfacePool& pool, const std::vector<RigFrame>& frames, const RigState& initial,
                           const AlignOptions& o, std::uint64_t seed, int& iterations, bool& converged) {
  std::mt19937_64 rng(seed);
  RigState st = initial;
  const int nf = static_cast<int>(frames.size());
  JointHistogram h(o.histogram_bins, 0.0f, 1.0f);
  const int per_frame = std::max(200, o.histogram_samples / 4);
  const int ng = o.rig_axis ? 10 : 6;
  converged = true;
  for (std::size_t l = 0; l < o.smoothing_px.size(); ++l) {
    const double sigma = o.smoothing_px[l], scale = std::max(sigma, 1.0);
    std::vector<std::vector<int>> idx(nf);
    for (int f = 0; f < nf; ++f) {
      frames[f].image->SetSmoothing(sigma, sigma <= o.sharp_silhouette_px);
      pool.DrawVisible(st.CamFromWorld(f), frames[f].k, o.border_px, per_frame, rng, idx[f], 20 * per_frame);
    }
    // The shared parameters by simplex on the summed MI, then each frame's angle on its own.
    const RigState ref = st;
    const Vec3 axis_centre = AxisCentre(pool, ref);
    const Vec3 centre_cam = ref.cam_from_table * axis_centre;
    const PixelScales ps = ScalesFor(centre_cam.z(), pool.radius(), frames[0].k);
    auto shared = [&](const Eigen::VectorXd& x) {
      RigState s = ref;
      s.cam_from_table = ApplyLocal(ref.cam_from_table, centre_cam, Vec6(x.head<6>()), ps);
      if (ng == 10) s.axis_from_world = MoveAxis(ref.axis_from_world, axis_centre, x.segment<4>(6), ps);
      return s;
    };
    const NelderMeadResult r = NelderMeadMaximise(
        [&](const Eigen::VectorXd& x) { return RigHistogramMi(pool, frames, shared(x), idx, h); },
        Eigen::VectorXd::Zero(ng), o.nm_initial_px * scale, o.nm_max_evals, 0.01 * scale, 1e-7 * nf);
    iterations += r.evaluations;
    converged = converged && r.evaluations < o.nm_max_evals;
    st = shared(r.x);
    if (o.rig_angles) {
      for (int f = 0; f < nf; ++f) {
        const double a0 = st.angle_deg[f];
        RigState s = st;
        const NelderMeadResult ra = NelderMeadMaximise(
            [&](const Eigen::VectorXd& x) {
              s.angle_deg[f] = a0 + x[0] * ps.rot * kRadToDeg;
              return RigHistogramMi(pool, frames, s, idx, h, f);
            },
            Eigen::VectorXd::Zero(1), o.nm_initial_px * scale, 40, 0.01 * scale, 1e-7);
        iterations += ra.evaluations;
        st.angle_deg[f] = a0 + ra.x[0] * ps.rot * kRadToDeg;
      }
    }
    CheckFinite(st);
  }
  return st;
}

}  // namespace

RigResult AlignRig(const SurfacePool& pool, const std::vector<RigFrame>& frames, const RigState& initial,
                   const AlignOptions& o_in, std::uint64_t seed) {
  const bool lights = o_in.estimator == AlignEstimator::kParzen &&
                      std::all_of(frames.begin(), frames.end(), [](const RigFrame& f) { return f.light_table; });
  const AlignOptions o = WithLight(o_in, lights && !frames.empty());
  if (frames.empty()) throw Error("rig alignment needs at least one colour frame");
  if (ModelDims(o, lights) == 0)
    throw Error("no model property left: the light's shading needs a light the calibration records "
                "(calibration.json $.lights) for every frame's light id", Code::kInvalidArgument);
  if (initial.angle_deg.size() != frames.size()) throw Error("rig alignment: one angle per frame expected");
  CheckFinite(initial);
  const auto t0 = std::chrono::steady_clock::now();
  RigResult res;
  std::vector<ParzenKernel> report(frames.size());
  res.frames.resize(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Pose3 p = initial.CamFromWorld(f);
    const Vec3 light = FrameLight(frames[f], initial, f);
    report[f] = ReportKernel(pool, *frames[f].image, frames[f].k, p, o, seed + f, UsedLight(o, &light));
    res.frames[f].mi_before =
        ReportMutualInformation(pool, *frames[f].image, frames[f].k, p, o, seed + f, report[f], UsedLight(o, &light));
  }
  RigState start = initial;
  AlignOptions local = o;
  if (o.coarse_search) {
    // The shared camera first, scored on a few frames spread over the turn.
    const int nf = static_cast<int>(frames.size());
    const int use = std::min(nf, o.coarse_rig_frames);
    std::vector<int> sel;
    std::vector<CoarseFrame> coarse;
    coarse.reserve(use);
    for (int i = 0; i < use; ++i) {
      sel.push_back(static_cast<int>(static_cast<long long>(i) * nf / use));
      coarse.emplace_back(pool, *frames[sel.back()].image, frames[sel.back()].k, o);
    }
    const Vec3 c = initial.cam_from_table * AxisCentre(pool, initial);
    const PixelScales ps = ScalesFor(c.z(), pool.radius(), frames[0].k);
    auto score = [&](const Vec6& th, int l) {
      RigState s = initial;
      s.cam_from_table = ApplyLocal(initial.cam_from_table, c, th, ps);
      double sum = 0;
      for (int i = 0; i < use; ++i) sum += coarse[i].Score(s.CamFromWorld(sel[i]), l);
      return sum;
    };
    const CoarseResult cr = CoarseSearch(score, coarse[0].levels(), o);
    start.cam_from_table = ApplyLocal(initial.cam_from_table, c, cr.theta, ps);
    CheckFinite(start);
    local.smoothing_px.erase(local.smoothing_px.begin(), local.smoothing_px.begin() + o.coarse_then_level);
    local.rig_iterations.erase(local.rig_iterations.begin(), local.rig_iterations.begin() + o.coarse_then_level);
  }
  res.state = o.estimator == AlignEstimator::kParzen
                  ? AlignRigParzen(pool, frames, start, local, seed, res.iterations, res.converged)
                  : AlignRigHistogram(pool, frames, start, local, seed, res.iterations, res.converged);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::size_t f = 0; f < frames.size(); ++f) {
    AlignResult& r = res.frames[f];
    r.cam_from_world = res.state.CamFromWorld(f);
    const Vec3 light = FrameLight(frames[f], res.state, f);
    r.mi_after = ReportMutualInformation(pool, *frames[f].image, frames[f].k, r.cam_from_world, o, seed + f,
                                         report[f], UsedLight(o, &light));
    r.iterations = res.iterations;
    r.converged = res.converged;
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (AlignResult& r : res.frames) r.seconds = res.seconds / frames.size();
  return res;
}

}  // namespace er
