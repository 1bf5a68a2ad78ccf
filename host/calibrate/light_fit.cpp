#include "host/calibrate/light_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Dense>
#include <unsupported/Eigen/LevenbergMarquardt>

namespace er {
namespace {

// n.(L - X) / |L - X|^3, clamped at 0 (the light behind the board).
double Shading(const Vec3& l, const ShadingSample& s) {
  const Vec3 to = l - s.point_table;
  const double ndl = s.normal_table.dot(to);
  if (ndl <= 0) return 0;
  const double d2 = to.squaredNorm();
  return ndl / (d2 * std::sqrt(d2));
}

// Gain and ambient for a fixed light position: linear least squares. Returns the RMS residual.
double SolveGainAmbient(const Vec3& l, const std::vector<ShadingSample>& s, std::size_t stride, double& gain,
                        double& ambient) {
  Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
  Eigen::Vector2d atb = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); i += stride, ++n) {
    const Eigen::Vector2d a(Shading(l, s[i]), 1.0);
    ata += a * a.transpose();
    atb += a * s[i].value;
  }
  const Eigen::Vector2d x = ata.ldlt().solve(atb);
  gain = x[0];
  ambient = x[1];
  double sum = 0;
  for (std::size_t i = 0; i < s.size(); i += stride) {
    const double r = ambient + gain * Shading(l, s[i]) - s[i].value;
    sum += r * r;
  }
  return std::sqrt(sum / std::max<std::size_t>(1, n));
}

// A start without a typed-in position: the best of a coarse grid of positions around and above
// the table (a rig's lamps stand between 0.3 and 2 m from its centre, above the table top).
Vec3 GridStart(const std::vector<ShadingSample>& s) {
  const std::size_t stride = std::max<std::size_t>(1, s.size() / 5000);
  Vec3 best = Vec3(0, -1, 1);
  double best_rms = std::numeric_limits<double>::infinity();
  for (double r : {0.4, 0.7, 1.0, 1.5, 2.0})
    for (int a = 0; a < 24; ++a)
      for (double e : {10.0, 25.0, 40.0, 55.0, 70.0, 85.0}) {
        const double az = a * 15.0 * M_PI / 180, el = e * M_PI / 180;
        const Vec3 l = r * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        double g = 0, amb = 0;
        const double rms = SolveGainAmbient(l, s, stride, g, amb);
        if (g > 0 && rms < best_rms) {
          best_rms = rms;
          best = l;
        }
      }
  return best;
}

// Residuals and their Jacobian in x = [Lx, Ly, Lz, gain, ambient].
struct ShadingFunctor : Eigen::DenseFunctor<double> {
  const std::vector<ShadingSample>& s;
  explicit ShadingFunctor(const std::vector<ShadingSample>& samples)
      : Eigen::DenseFunctor<double>(5, static_cast<int>(samples.size())), s(samples) {}
  int operator()(const InputType& x, ValueType& f) const {
    const Vec3 l = x.head<3>();
    for (std::size_t i = 0; i < s.size(); ++i) f[i] = x[4] + x[3] * Shading(l, s[i]) - s[i].value;
    return 0;
  }
  int df(const InputType& x, JacobianType& j) const {
    const Vec3 l = x.head<3>();
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3 to = l - s[i].point_table;
      const double ndl = s[i].normal_table.dot(to), d2 = to.squaredNorm(), d = std::sqrt(d2);
      const int r = static_cast<int>(i);
      if (ndl <= 0) {
        j.row(r) << 0, 0, 0, 0, 1;
        continue;
      }
      const double shade = ndl / (d2 * d);
      // d/dL [n.v / |v|^3] = n / |v|^3 - 3 (n.v) v / |v|^5
      const Vec3 grad = s[i].normal_table / (d2 * d) - 3 * ndl * to / (d2 * d2 * d);
      j.row(r) << x[3] * grad.x(), x[3] * grad.y(), x[3] * grad.z(), shade, 1;
    }
    return 0;
  }
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const std::size_t k = static_cast<std::size_t>(q * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

Status LightFitOptions::Check() const {
  if (min_views < 1) return {Code::kInvalidArgument, "min_views: at least 1"};
  if (min_samples < 5) return {Code::kInvalidArgument, "min_samples: at least 5"};
  if (min_contrast < 0) return {Code::kInvalidArgument, "min_contrast: expected >= 0"};
  if (max_iterations < 1) return {Code::kInvalidArgument, "max_iterations: at least 1"};
  return Status::Ok();
}

nlohmann::json LightFit::ToJson() const {
  return {{"rms", rms}, {"samples", samples}, {"views", views}, {"gain", gain}, {"ambient", ambient},
          {"contrast", contrast}};
}

double LightModel(const Vec3& light_table, double gain, double ambient, const ShadingSample& s) {
  return ambient + gain * Shading(light_table, s);
}

LightFit FitLightPosition(int id, const std::vector<std::vector<ShadingSample>>& views, const Vec3* initial,
                          const LightFitOptions& o) {
  LightFit f;
  f.id = id;
  std::vector<ShadingSample> s;
  for (const std::vector<ShadingSample>& v : views) {
    if (v.empty()) continue;
    ++f.views;
    s.insert(s.end(), v.begin(), v.end());
  }
  f.samples = static_cast<int>(s.size());
  char why[256];
  if (f.views < o.min_views || f.samples < o.min_samples) {
    std::snprintf(why, sizeof why, "light %d: %d white-paper samples in %d views (at least %d in %d needed)", id,
                  f.samples, f.views, o.min_samples, o.min_views);
    throw Error(why, Code::kNotFound);
  }
  Eigen::VectorXd x(5);
  x.head<3>() = initial ? *initial : GridStart(s);
  double g = 0, amb = 0;
  SolveGainAmbient(x.head<3>(), s, 1, g, amb);
  x[3] = g;
  x[4] = amb;
  ShadingFunctor fn(s);
  Eigen::LevenbergMarquardt<ShadingFunctor> lm(fn);
  lm.setMaxfev(o.max_iterations * 10);
  lm.minimize(x);
  f.position_table = x.head<3>();
  f.gain = x[3];
  f.ambient = x[4];
  std::vector<double> lit;
  lit.reserve(s.size());
  double sum = 0;
  for (const ShadingSample& p : s) {
    const double r = LightModel(f.position_table, f.gain, f.ambient, p) - p.value;
    sum += r * r;
    lit.push_back(f.gain * Shading(f.position_table, p));
  }
  f.rms = std::sqrt(sum / s.size());
  f.contrast = Percentile(lit, 0.95) - Percentile(lit, 0.05);
  if (!(f.gain > 0) || !std::isfinite(f.position_table.norm()) || f.contrast < o.min_contrast) {
    std::snprintf(why, sizeof why,
                  "light %d: its shading on the board spans %.4f in linear intensity (at least %.4f needed, gain "
                  "%.3g): the light did not light the board",
                  id, f.contrast, o.min_contrast, f.gain);
    throw Error(why, Code::kNotFound);
  }
  return f;
}

}  // namespace er
