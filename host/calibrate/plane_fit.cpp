#include "host/calibrate/plane_fit.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "common/json_reader.h"

namespace er {
namespace {

// Least-squares plane through `pts` (indices `idx`): centroid and smallest scatter direction.
void LeastSquaresPlane(const std::vector<Vec3>& pts, const std::vector<int>& idx, Vec3& n, double& d) {
  Vec3 c = Vec3::Zero();
  for (int i : idx) c += pts[static_cast<std::size_t>(i)];
  c /= static_cast<double>(idx.size());
  Mat3 s = Mat3::Zero();
  for (int i : idx) {
    const Vec3 q = pts[static_cast<std::size_t>(i)] - c;
    s += q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(s);
  n = es.eigenvectors().col(0);
  d = -n.dot(c);
}

std::vector<int> Inliers(const std::vector<Vec3>& pts, const Vec3& n, double d, double tol) {
  std::vector<int> in;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (std::abs(n.dot(pts[i]) + d) <= tol) in.push_back(static_cast<int>(i));
  return in;
}

}  // namespace

Status PlaneFitOptions::Check() const {
  Problems p;
  if (!(inlier_mm > 0)) p.Add("inlier_mm", "expected > 0");
  if (iterations < 1) p.Add("iterations", "expected >= 1");
  return p.ToStatus("plane fit options");
}

PlaneFit FitPlaneRansac(const std::vector<Vec3>& points, const PlaneFitOptions& o) {
  if (points.size() < 3) throw Error("plane fit: " + std::to_string(points.size()) + " points, 3 needed", Code::kNotFound);
  const double tol = o.inlier_mm * 1e-3;
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
  std::vector<int> best;
  for (int it = 0; it < o.iterations; ++it) {
    const Vec3 &a = points[pick(rng)], &b = points[pick(rng)], &c = points[pick(rng)];
    const Vec3 nn = (b - a).cross(c - a);
    if (nn.norm() < 1e-12) continue;
    const Vec3 n = nn.normalized();
    std::vector<int> in = Inliers(points, n, -n.dot(a), tol);
    if (in.size() > best.size()) best = std::move(in);
  }
  if (best.size() * 2 < points.size())
    throw Error("plane fit: no plane holds half of the " + std::to_string(points.size()) + " stripe points (best " +
                    std::to_string(best.size()) + " within " + std::to_string(o.inlier_mm) + " mm)",
                Code::kNotFound);
  PlaneFit f;
  LeastSquaresPlane(points, best, f.normal, f.d);
  best = Inliers(points, f.normal, f.d, tol);
  LeastSquaresPlane(points, best, f.normal, f.d);
  if (f.d < 0) {
    f.normal = -f.normal;
    f.d = -f.d;
  }
  double ss = 0;
  for (int i : best) ss += std::pow(f.normal.dot(points[static_cast<std::size_t>(i)]) + f.d, 2);
  f.rms_mm = std::sqrt(ss / best.size()) * 1e3;
  f.inliers = static_cast<int>(best.size());
  f.points = static_cast<int>(points.size());
  return f;
}

nlohmann::json PlaneFit::ToJson() const {
  return {{"plane_cam", PlaneCam()}, {"rms_mm", rms_mm}, {"inliers", inliers}, {"points", points}};
}

}  // namespace er
