#include "host/calibrate/sphere_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Dense>

namespace er {
namespace {

template <typename... A>
std::string Fmt(const char* f, A... a) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a...);
  return buf;
}

Error FitError(const std::string& what) { return Error("sphere fit: " + what, Code::kFault); }

// Gauss-Newton on r_i = |p_i - c| - R over the points `use` selects; false when it does not
// settle within max_iterations.
bool RefineGeometric(const std::vector<Vec3>& p, const std::vector<int>& use, const SphereFitOptions& o,
                     Vec3& c, double& r) {
  for (int it = 0; it < o.max_iterations; ++it) {
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (int i : use) {
      const Vec3 d = p[i] - c;
      const double len = d.norm();
      if (len <= 0) continue;
      Eigen::Vector4d j;
      j << -d / len, -1.0;
      jtj += j * j.transpose();
      jtr += j * (len - r);
    }
    const Eigen::Vector4d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) return false;
    c += step.head<3>();
    r += step[3];
    if (step.norm() < o.step_tolerance_m) return r > 0;
  }
  return false;
}

std::vector<double> Residuals(const std::vector<Vec3>& p, const Vec3& c, double r) {
  std::vector<double> out(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[i] = (p[i] - c).norm() - r;
  return out;
}

// 1.4826 x the median absolute residual: sigma for Gaussian noise, and unmoved by the outliers
// that an RMS would let set their own threshold.
double RobustSigma(const std::vector<double>& res) {
  std::vector<double> a(res.size());
  for (std::size_t i = 0; i < res.size(); ++i) a[i] = std::abs(res[i]);
  const auto mid = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
  std::nth_element(a.begin(), mid, a.end());
  return 1.4826 * *mid;
}

}  // namespace

Status SphereFitOptions::Check() const {
  if (min_points < 4) return {Code::kInvalidArgument, "sphere fit min_points must be >= 4"};
  if (!(outlier_sigmas > 0)) return {Code::kInvalidArgument, "sphere fit outlier_sigmas must be > 0"};
  if (!(min_sigma_m > 0)) return {Code::kInvalidArgument, "sphere fit min_sigma_m must be > 0"};
  if (max_rounds < 1) return {Code::kInvalidArgument, "sphere fit max_rounds must be >= 1"};
  if (max_iterations < 1) return {Code::kInvalidArgument, "sphere fit max_iterations must be >= 1"};
  if (!(step_tolerance_m > 0)) return {Code::kInvalidArgument, "sphere fit step_tolerance_m must be > 0"};
  return Status::Ok();
}

nlohmann::json SphereFit::ToJson() const {
  return {{"centre", {centre.x(), centre.y(), centre.z()}}, {"radius", radius}, {"rms", rms},
          {"sigma", sigma}, {"points", points}, {"inliers", inliers}, {"rounds", rounds}};
}

SphereFit FitSphereAlgebraic(const std::vector<Vec3>& points) {
  if (points.size() < 4) throw FitError(Fmt("%zu points; a sphere needs at least 4", points.size()));
  // Centred and scaled to unit spread, so the normal equations are well conditioned at any size.
  Vec3 mean = Vec3::Zero();
  for (const Vec3& q : points) mean += q;
  mean /= static_cast<double>(points.size());
  double spread = 0;
  for (const Vec3& q : points) spread += (q - mean).squaredNorm();
  spread = std::sqrt(spread / static_cast<double>(points.size()));
  if (!(spread > 0)) throw FitError("all points coincide");
  Eigen::MatrixXd a(points.size(), 4);
  Eigen::VectorXd b(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 q = (points[i] - mean) / spread;
    a.row(static_cast<Eigen::Index>(i)) << q.x(), q.y(), q.z(), 1.0;
    b[static_cast<Eigen::Index>(i)] = -q.squaredNorm();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 4) throw FitError("the points lie on one plane");
  const Eigen::Vector4d x = qr.solve(b);
  const Vec3 c = -0.5 * x.head<3>();
  const double r2 = c.squaredNorm() - x[3];
  if (!(r2 > 0) || !c.allFinite()) throw FitError("no real sphere through the points");
  SphereFit f;
  f.centre = mean + spread * c;
  f.radius = spread * std::sqrt(r2);
  f.points = f.inliers = static_cast<int>(points.size());
  const std::vector<double> res = Residuals(points, f.centre, f.radius);
  double ss = 0;
  for (double e : res) ss += e * e;
  f.rms = std::sqrt(ss / static_cast<double>(res.size()));
  return f;
}

SphereFit FitSphere(const std::vector<Vec3>& points, const SphereFitOptions& o) {
  ThrowIfError(o.Check());
  if (points.size() < static_cast<std::size_t>(o.min_points))
    throw FitError(Fmt("%zu points; at least %d are needed", points.size(), o.min_points));
  SphereFit f = FitSphereAlgebraic(points);
  std::vector<int> use(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) use[i] = static_cast<int>(i);
  for (int round = 1; round <= o.max_rounds; ++round) {
    if (!RefineGeometric(points, use, o, f.centre, f.radius))
      throw FitError(Fmt("Gauss-Newton did not converge in %d steps (round %d, %zu points)", o.max_iterations,
                         round, use.size()));
    const std::vector<double> res = Residuals(points, f.centre, f.radius);
    std::vector<double> used_res;
    for (int i : use) used_res.push_back(res[i]);
    f.sigma = std::max(RobustSigma(used_res), o.min_sigma_m);
    std::vector<int> next;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (std::abs(res[i]) <= o.outlier_sigmas * f.sigma) next.push_back(static_cast<int>(i));
    if (next.size() < static_cast<std::size_t>(o.min_points))
      throw FitError(Fmt("%zu of %zu points within %.1f sigma; at least %d are needed", next.size(), points.size(),
                         o.outlier_sigmas, o.min_points));
    f.rounds = round;
    if (next == use) {
      double ss = 0;
      for (int i : use) ss += res[i] * res[i];
      f.rms = std::sqrt(ss / static_cast<double>(use.size()));
      f.inliers = static_cast<int>(use.size());
      return f;
    }
    use = std::move(next);
  }
  throw FitError(Fmt("the inliers still changed after %d rejection rounds", o.max_rounds));
}

}  // namespace er
