#include "host/align/coarse_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "host/align/nelder_mead.h"

namespace er {
namespace {

constexpr int kVBins = 32;
constexpr int kFacingBins = 4;
constexpr int kReflectanceBins = 4;
constexpr int kLabels = 1 + kFacingBins * kReflectanceBins;

}  // namespace

CoarseFrame::CoarseFrame(const SurfacePool& pool, const AlignImage& image, const Intrinsics& k,
                         const AlignOptions& o)
    : pool_(pool), k_(k), use_reflectance_(o.use_reflectance) {
  const int W = image.width(), H = image.height();
  std::vector<float> luma(static_cast<std::size_t>(W) * H, 0.0f);
  for (int c = 0; c < image.channels(); ++c) {
    const std::vector<float>& r = image.raw(c);
    for (std::size_t i = 0; i < luma.size(); ++i) luma[i] += r[i] / image.channels();
  }
  for (int f : o.coarse_factors) {
    Level l;
    l.factor = f;
    l.w = (W + f - 1) / f;
    l.h = (H + f - 1) / f;
    l.v.assign(static_cast<std::size_t>(l.w) * l.h, 0.0f);
    std::vector<int> n(l.v.size(), 0);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const std::size_t j = static_cast<std::size_t>(y / f) * l.w + x / f;
        l.v[j] += luma[static_cast<std::size_t>(y) * W + x];
        ++n[j];
      }
    for (std::size_t j = 0; j < l.v.size(); ++j) l.v[j] /= std::max(n[j], 1);
    levels_.push_back(std::move(l));
  }
  // A fixed random subset of the pool; coarser levels splat a prefix of it.
  points_.resize(pool.points().size());
  std::iota(points_.begin(), points_.end(), 0);
  std::mt19937_64 rng(o.seed ^ 0xc0a75eull);
  std::shuffle(points_.begin(), points_.end(), rng);
  points_.resize(std::min<std::size_t>(points_.size(), o.coarse_points));
  // Reflectance by quartiles of its own distribution: any scale or range of the scanner's.
  std::vector<float> refl;
  for (int i : points_) refl.push_back(pool.points()[i].reflectance);
  std::vector<float> sorted = refl;
  std::sort(sorted.begin(), sorted.end());
  float q[kReflectanceBins - 1];
  for (int b = 1; b < kReflectanceBins; ++b) q[b - 1] = sorted.empty() ? 0 : sorted[sorted.size() * b / kReflectanceBins];
  refl_bin_.resize(points_.size(), 0);
  if (use_reflectance_)
    for (std::size_t a = 0; a < refl.size(); ++a)
      refl_bin_[a] = static_cast<unsigned char>(std::upper_bound(q, q + kReflectanceBins - 1, refl[a]) - q);
}

double CoarseFrame::Score(const Pose3& pose, int level) const {
  const Level& l = levels_[level];
  const std::size_t npx = static_cast<std::size_t>(l.w) * l.h;
  zbuf_.assign(npx, std::numeric_limits<float>::infinity());
  label_.assign(npx, 0);
  // About the same number of points per low-resolution pixel at every level.
  const double ratio = double(levels_.back().factor) / l.factor;
  const std::size_t n = std::min(points_.size(), static_cast<std::size_t>(points_.size() * ratio * ratio) + 1);
  const auto& pts = pool_.points();
  const Mat3 r = pose.linear();
  const Vec3 t = pose.translation();
  const double inv_f = 1.0 / l.factor;
  for (std::size_t a = 0; a < n; ++a) {
    const SurfacePoint& s = pts[points_[a]];
    const Vec3 pc = r * s.p.cast<double>() + t;
    if (pc.z() <= 1e-6) continue;
    const Eigen::Vector2d px = k_.Project(pc) * inv_f;
    const double x = px.x(), y = px.y();
    if (x < 0 || y < 0 || x >= l.w || y >= l.h) continue;
    const std::size_t j = static_cast<std::size_t>(y) * l.w + static_cast<std::size_t>(x);
    const float z = static_cast<float>(pc.z());
    if (z >= zbuf_[j]) continue;
    zbuf_[j] = z;
    const double facing = std::max(0.0, -(r * s.n.cast<double>()).dot(pc) / pc.norm());
    const int qf = std::min(kFacingBins - 1, static_cast<int>(facing * kFacingBins));
    const int qr = refl_bin_[a];
    label_[j] = static_cast<unsigned char>(1 + qr * kFacingBins + qf);
  }
  hist_.assign(kLabels * kVBins, 0.0);
  for (std::size_t j = 0; j < npx; ++j) {
    // Linear binning of v, as JointHistogram does, so the score moves smoothly.
    const float fv = std::clamp(l.v[j], 0.0f, 1.0f) * kVBins - 0.5f;
    const int v0 = static_cast<int>(std::floor(fv));
    const float w = fv - v0;
    double* row = hist_.data() + label_[j] * kVBins;
    row[std::clamp(v0, 0, kVBins - 1)] += 1 - w;
    row[std::clamp(v0 + 1, 0, kVBins - 1)] += w;
  }
  double pu[kLabels] = {0}, pv[kVBins] = {0};
  for (int u = 0; u < kLabels; ++u)
    for (int v = 0; v < kVBins; ++v) {
      pu[u] += hist_[u * kVBins + v];
      pv[v] += hist_[u * kVBins + v];
    }
  const double total = static_cast<double>(npx);
  double mi = 0;
  for (int u = 0; u < kLabels; ++u)
    for (int v = 0; v < kVBins; ++v) {
      const double p = hist_[u * kVBins + v];
      if (p > 0) mi += p * std::log(p * total / (pu[u] * pv[v]));
    }
  return mi / total;
}

CoarseResult CoarseSearch(const std::function<double(const Vec6&, int)>& score, int levels, const AlignOptions& o) {
  CoarseResult res;
  // The grid over the translation across the image at the coarsest level.
  const int half = static_cast<int>(std::floor(o.coarse_range_px / o.coarse_step_px));
  const int side = 2 * half + 1;
  std::vector<double> grid(static_cast<std::size_t>(side) * side);
  for (int iy = 0; iy < side; ++iy)
    for (int ix = 0; ix < side; ++ix) {
      Vec6 th = Vec6::Zero();
      th[3] = (ix - half) * o.coarse_step_px;
      th[4] = (iy - half) * o.coarse_step_px;
      grid[static_cast<std::size_t>(iy) * side + ix] = score(th, 0);
      ++res.evaluations;
    }
  // The best cells, at least 3 grid steps apart (the rest are the same basin).
  std::vector<int> order(grid.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return grid[a] > grid[b]; });
  std::vector<Vec6> starts;
  for (int c : order) {
    if (static_cast<int>(starts.size()) >= o.coarse_starts) break;
    Vec6 th = Vec6::Zero();
    th[3] = (c % side - half) * o.coarse_step_px;
    th[4] = (c / side - half) * o.coarse_step_px;
    bool near = false;
    for (const Vec6& s : starts) near = near || (s - th).norm() < 3 * o.coarse_step_px;
    if (!near) starts.push_back(th);
  }
  // Nelder-Mead over all six from each start, level by level; the worse half stops each level.
  std::vector<double> values(starts.size(), 0.0);
  for (int l = 0; l < levels; ++l) {
    const double step = o.coarse_factors[l];
    for (std::size_t s = 0; s < starts.size(); ++s) {
      const Vec6 base = starts[s];
      const NelderMeadResult r = NelderMeadMaximise(
          [&](const Eigen::VectorXd& x) { return score(base + Vec6(x), l); }, Eigen::VectorXd::Zero(6), step,
          o.coarse_evals, 0.05 * step, 1e-6);
      res.evaluations += r.evaluations;
      starts[s] = base + Vec6(r.x);
      values[s] = r.value;
    }
    std::vector<int> idx(starts.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return values[a] > values[b]; });
    const std::size_t keep = l + 1 < levels ? std::max<std::size_t>(1, (starts.size() + 1) / 2) : 1;
    std::vector<Vec6> next;
    std::vector<double> next_v;
    for (std::size_t i = 0; i < keep; ++i) {
      next.push_back(starts[idx[i]]);
      next_v.push_back(values[idx[i]]);
    }
    starts = std::move(next);
    values = std::move(next_v);
  }
  res.theta = starts[0];
  res.score = values[0];
  return res;
}

}  // namespace er
