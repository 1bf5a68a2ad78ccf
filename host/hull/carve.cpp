#include "host/hull/carve.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

#include <Eigen/Dense>

#include "common/status.h"

namespace er {
namespace {

// One view, ready to be sampled many times.
struct ViewSampler {
  Eigen::Matrix3f r;
  Eigen::Vector3f t;
  Intrinsics k;
  float f;  // mean focal length: pixels per metre at unit depth, for the distance's scale
  int w, h;
  std::vector<float> sd;  // pixels, > 0 outside the silhouette

  explicit ViewSampler(const HullView& v)
      : r(v.cam_from_world.linear().cast<float>()),
        t(v.cam_from_world.translation().cast<float>()),
        k(v.intrinsics), f(float(0.5 * (v.intrinsics.fx + v.intrinsics.fy))),
        w(v.silhouette.width), h(v.silhouette.height), sd(SignedDistance(v.silhouette)) {}

  // Pixel coordinates (pixel index space); false behind the camera or outside the image.
  bool Project(const Eigen::Vector3f& p, float& u, float& v, float& z) const {
    const Eigen::Vector3f c = r * p + t;
    if (c.z() <= 1e-6f) return false;
    z = c.z();
    // Our pixel centres are at +0.5; the distance image is indexed by pixel.
    const Eigen::Vector2f px = k.ProjectT<float>(c);
    u = px.x() - 0.5f;
    v = px.y() - 0.5f;
    return u >= 0 && v >= 0 && u <= float(w - 1) && v <= float(h - 1);
  }

  // Signed distance to the silhouette's cone in metres at the point's depth; false when the
  // view says nothing about the point.
  bool Sample(const Eigen::Vector3f& p, float& out) const {
    float u, v, z;
    if (!Project(p, u, v, z)) return false;
    const int x0 = std::min(int(u), w - 2), y0 = std::min(int(v), h - 2);
    const float a = u - float(x0), b = v - float(y0);
    const float* row0 = sd.data() + static_cast<std::size_t>(y0) * w + x0;
    const float* row1 = row0 + w;
    const float d = (1 - b) * ((1 - a) * row0[0] + a * row0[1]) + b * ((1 - a) * row1[0] + a * row1[1]);
    out = d * z / f;
    return true;
  }
};

std::vector<ViewSampler> Samplers(const std::vector<HullView>& views) {
  std::vector<ViewSampler> out;
  for (const HullView& v : views)
    if (v.carve) out.emplace_back(v);
  if (out.size() < 2) throw Error("a hull needs at least two views with good silhouettes, got " + std::to_string(out.size()));
  return out;
}

// The hull's signed distance at p; stops early once p is surely outside (> `stop`). A point no
// view sees is outside.
float HullSdf(const std::vector<ViewSampler>& s, const Eigen::Vector3f& p, float stop) {
  float best = -std::numeric_limits<float>::infinity();
  bool seen = false;
  for (const ViewSampler& v : s) {
    float d;
    if (!v.Sample(p, d)) continue;
    seen = true;
    if (d > best) best = d;
    if (best > stop) break;
  }
  return seen ? best : std::numeric_limits<float>::infinity();
}

// fn(x) for x in [0, n) on both cores (the host has no task library; this is all it needs).
template <typename Fn>
void ForSlices(int n, Fn&& fn) {
  const int workers = std::max(1, std::min(2, static_cast<int>(std::thread::hardware_concurrency())));
  std::vector<std::thread> pool;
  for (int w = 0; w < workers; ++w)
    pool.emplace_back([&, w] {
      for (int x = w; x < n; x += workers) fn(x);
    });
  for (auto& t : pool) t.join();
}

AlignedBox Grow(AlignedBox b, double d) {
  b.lo.array() -= d;
  b.hi.array() += d;
  return b;
}

}  // namespace

AlignedBox FrustumBox(const std::vector<HullView>& views) {
  const std::vector<ViewSampler> s = Samplers(views);
  // The point nearest every optical axis (least squares), and how far the cameras are from it.
  Mat3 a = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  std::vector<Vec3> centres;
  for (const HullView& v : views) {
    if (!v.carve) continue;
    const Mat3 r = v.cam_from_world.linear();
    const Vec3 c = -r.transpose() * v.cam_from_world.translation();
    const Vec3 d = r.transpose() * Vec3::UnitZ();
    const Mat3 p = Mat3::Identity() - d * d.transpose();
    a += p;
    b += p * c;
    centres.push_back(c);
  }
  const Vec3 focus = a.ldlt().solve(b);
  double dist = 0;
  for (const Vec3& c : centres) dist += (c - focus).norm();
  dist /= double(centres.size());
  if (!std::isfinite(dist) || dist <= 0) throw Error("the cameras' optical axes do not meet");
  const int n = 64;
  const double half = 0.5 * dist;
  const double step = 2 * half / n;
  AlignedBox box{Vec3::Constant(1e300), Vec3::Constant(-1e300)};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Vec3 p = focus + Vec3(-half + (i + 0.5) * step, -half + (j + 0.5) * step, -half + (k + 0.5) * step);
        const Eigen::Vector3f pf = p.cast<float>();
        bool all = true;
        for (const ViewSampler& v : s) {
          float u, vv, z;
          if (!v.Project(pf, u, vv, z)) {
            all = false;
            break;
          }
        }
        if (!all) continue;
        box.lo = box.lo.cwiseMin(p);
        box.hi = box.hi.cwiseMax(p);
      }
  if (box.lo.x() > box.hi.x()) throw Error("the carving views' frusta have no point in common");
  return Grow(box, step);
}

AlignedBox CoarseHullBox(const std::vector<HullView>& views, const AlignedBox& frustum, int cells) {
  const std::vector<ViewSampler> s = Samplers(views);
  const double cell = frustum.Size().maxCoeff() / cells;
  const Eigen::Vector3i n = (frustum.Size() / cell).array().ceil().cast<int>().max(1);
  // Conservative: a cell survives when its centre is within half a cell diagonal of every cone.
  const float slack = float(0.5 * std::sqrt(3.0) * cell);
  AlignedBox box{Vec3::Constant(1e300), Vec3::Constant(-1e300)};
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int k = 0; k < n.z(); ++k) {
        const Vec3 p = frustum.lo + cell * Vec3(i + 0.5, j + 0.5, k + 0.5);
        if (HullSdf(s, p.cast<float>(), slack) > slack) continue;
        box.lo = box.lo.cwiseMin(p);
        box.hi = box.hi.cwiseMax(p);
      }
  if (box.lo.x() > box.hi.x())
    throw Error("no point is inside every silhouette: the poses and the silhouettes disagree");
  return Grow(box, cell);
}

CarveGrid CarveHull(const std::vector<HullView>& views, const AlignedBox& box, int voxels,
                    double margin_voxels, double truncation_voxels) {
  const std::vector<ViewSampler> s = Samplers(views);
  CarveGrid g;
  g.n = voxels;
  g.voxel = box.Size().maxCoeff() / std::max(1.0, voxels - 2 * margin_voxels);
  g.origin = 0.5 * (box.lo + box.hi) - Vec3::Constant(0.5 * g.n * g.voxel);
  const float trunc = float(truncation_voxels * g.voxel);
  const int n = g.n;
  g.sdf.assign(static_cast<std::size_t>(n) * n * n, trunc);
  std::vector<std::size_t> inside(n, 0);
  ForSlices(n, [&](int x) {
    for (int y = 0; y < n; ++y)
      for (int z = 0; z < n; ++z) {
        if (x == 0 || y == 0 || z == 0 || x == n - 1 || y == n - 1 || z == n - 1) continue;
        const Vec3 p = g.origin + g.voxel * Vec3(x + 0.5, y + 0.5, z + 0.5);
        const float d = std::clamp(HullSdf(s, p.cast<float>(), trunc), -trunc, trunc);
        g.sdf[(static_cast<std::size_t>(x) * n + y) * n + z] = d;
        inside[x] += d < 0;
      }
  });
  for (std::size_t c : inside) g.inside += c;
  return g;
}

}  // namespace er
