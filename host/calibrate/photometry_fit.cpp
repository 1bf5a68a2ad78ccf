#include "host/calibrate/photometry_fit.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>
#include <unsupported/Eigen/LevenbergMarquardt>
#include <unsupported/Eigen/NumericalDiff>

#include "common/log.h"

namespace er {
namespace {

// The bracket: per exposure (ascending), the mean code of every grid pixel's three channels.
struct Bracket {
  int width = 0, height = 0, stride = 1;
  std::vector<double> exposure_us;
  std::vector<std::vector<float>> mean_code;  // [exposure][(gy * gw + gx) * 3 + c], RGB
  int grid_w() const { return (width + stride - 1) / stride; }
  int grid_h() const { return (height + stride - 1) / stride; }
};

Bracket ReadBracket(const Dataset& d, const std::vector<const FrameTag*>& frames, int stride) {
  std::map<long long, std::vector<const FrameTag*>> by_exposure;  // 0.01 us bins
  for (const FrameTag* t : frames) by_exposure[std::llround(t->exposure_us * 100)].push_back(t);
  Bracket b;
  b.stride = stride;
  for (const auto& [key, tags] : by_exposure) {
    std::vector<double> sum;
    for (const FrameTag* t : tags) {
      const cv::Mat bgr = cv::imread(d.PathOf(*t), cv::IMREAD_COLOR);
      if (bgr.empty()) throw Error(d.PathOf(*t) + ": cannot read the white-card frame", Code::kDataLoss);
      if (b.width == 0) {
        b.width = bgr.cols;
        b.height = bgr.rows;
      }
      if (bgr.cols != b.width || bgr.rows != b.height)
        throw Error(d.PathOf(*t) + ": the white-card frames differ in size", Code::kInvalidArgument);
      sum.resize(static_cast<std::size_t>(b.grid_w()) * b.grid_h() * 3, 0.0);
      for (int gy = 0; gy < b.grid_h(); ++gy)
        for (int gx = 0; gx < b.grid_w(); ++gx) {
          const cv::Vec3b p = bgr.at<cv::Vec3b>(gy * stride, gx * stride);
          const std::size_t i = (static_cast<std::size_t>(gy) * b.grid_w() + gx) * 3;
          for (int c = 0; c < 3; ++c) sum[i + c] += p[2 - c];
        }
    }
    std::vector<float> mean(sum.size());
    for (std::size_t i = 0; i < sum.size(); ++i) mean[i] = static_cast<float>(sum[i] / tags.size());
    b.exposure_us.push_back(key / 100.0);
    b.mean_code.push_back(std::move(mean));
  }
  return b;
}

// The hat weight of Debevec and Malik: codes near the ends are noise- or clip-bound.
double Hat(double z) { return std::min(z, 255.0 - z) / 127.5; }

// Step 1: Debevec and Malik's least squares in log g at the 256 codes (fractional codes
// interpolated between their two nodes) and each sample's log irradiance, with a second-difference
// smoothness term and log g(128) = 0; solved by the normal equations. Then g = exp, made
// non-decreasing and scaled to g(255) = 1.
std::vector<double> FitInverseResponse(const Bracket& b, const PhotometryFitOptions& o, double& rms) {
  const std::size_t cells = b.mean_code.front().size();
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(o.samples), cells);
  const int unknowns = 256 + static_cast<int>(n);
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(unknowns, unknowns);
  Eigen::VectorXd atb = Eigen::VectorXd::Zero(unknowns);
  // One row: sum_k w_k x[idx_k] = rhs, weighted by `w`.
  auto add_row = [&](const std::vector<std::pair<int, double>>& row, double rhs, double w) {
    for (const auto& [i, a] : row) {
      for (const auto& [j, c] : row) ata(i, j) += w * w * a * c;
      atb[i] += w * w * a * rhs;
    }
  };
  // One observation: sample s's code z (between nodes z0 and z0 + 1) at log exposure log_t.
  struct Observation {
    int sample, z0;
    double t, log_t, weight;
  };
  std::vector<Observation> obs;
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t cell = s * cells / n;
    for (std::size_t j = 0; j < b.exposure_us.size(); ++j) {
      const double z = b.mean_code[j][cell];
      if (z <= o.min_code || z >= o.max_code) continue;
      const int z0 = std::min(254, static_cast<int>(z));
      obs.push_back({static_cast<int>(s), z0, z - z0, std::log(b.exposure_us[j]), Hat(z)});
    }
  }
  for (const Observation& v : obs)
    add_row({{v.z0, 1 - v.t}, {v.z0 + 1, v.t}, {256 + v.sample, -1.0}}, v.log_t, v.weight);
  if (obs.size() < 4 * 256)
    throw Error("white card: " + std::to_string(obs.size()) +
                    " unclipped samples over the bracket: too few to fit the response (is the card in view and lit?)",
                Code::kNotFound);
  for (int z = 1; z < 255; ++z) add_row({{z - 1, 1.0}, {z, -2.0}, {z + 1, 1.0}}, 0.0, o.smoothness * Hat(z));
  add_row({{128, 1.0}}, 0.0, 1.0);
  // A sample no exposure saw unclipped has no row: a tiny ridge keeps its unknown defined.
  ata.diagonal().array() += 1e-9;
  const Eigen::VectorXd x = ata.ldlt().solve(atb);
  std::vector<double> g(256);
  double top = 0;
  for (int z = 0; z < 256; ++z) g[z] = top = std::max(top, std::exp(x[z]));
  for (double& v : g) v /= top;
  // The residual of the data rows, as a relative error of the linear values.
  double sum = 0;
  for (const Observation& v : obs) {
    const double log_g = (1 - v.t) * x[v.z0] + v.t * x[v.z0 + 1];
    const double e = std::expm1(log_g - x[256 + v.sample] - v.log_t);
    sum += e * e;
  }
  rms = std::sqrt(sum / obs.size());
  return g;
}

struct FlatSample {
  double x, y;  // pixel position
  int channel;
  double value; // linear, per exposure-microsecond
};

// Step 2's model: value = gain[c] * (1 + v1 r^2 + v2 r^4 + v3 r^6), r about (cx, cy) over the
// half-diagonal. x = [cx, cy, v1, v2, v3, gain_r, gain_g, gain_b]; residuals relative.
struct FlatFunctor : Eigen::DenseFunctor<double> {
  const std::vector<FlatSample>& s;
  double half_diagonal;
  FlatFunctor(const std::vector<FlatSample>& samples, double hd)
      : Eigen::DenseFunctor<double>(8, static_cast<int>(samples.size())), s(samples), half_diagonal(hd) {}
  int operator()(const InputType& x, ValueType& f) const {
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double dx = (s[i].x - x[0]) / half_diagonal, dy = (s[i].y - x[1]) / half_diagonal;
      const double r2 = dx * dx + dy * dy;
      const double v = 1 + r2 * (x[2] + r2 * (x[3] + r2 * x[4]));
      f[static_cast<Eigen::Index>(i)] = x[5 + s[i].channel] * v / s[i].value - 1;
    }
    return 0;
  }
};

std::vector<FlatSample> FlatSamples(const Bracket& b, const Photometry& p, const PhotometryFitOptions& o) {
  std::vector<FlatSample> out;
  const std::size_t cells = b.mean_code.front().size();
  for (std::size_t i = 0; i < cells; ++i) {
    double sum = 0, weight = 0;
    for (std::size_t j = 0; j < b.exposure_us.size(); ++j) {
      const double code = b.mean_code[j][i];
      if (code <= o.min_code || code >= o.max_code) continue;
      // Brighter codes have the smaller relative noise.
      const double w = code;
      sum += w * p.InverseResponse(code) / b.exposure_us[j];
      weight += w;
    }
    if (weight <= 0) continue;
    const std::size_t g = i / 3;
    const int gx = static_cast<int>(g % b.grid_w()), gy = static_cast<int>(g / b.grid_w());
    out.push_back({gx * b.stride + 0.5, gy * b.stride + 0.5, static_cast<int>(i % 3), sum / weight});
  }
  return out;
}

void FitFlatField(const Bracket& b, PhotometryFit& fit, const PhotometryFitOptions& o) {
  Photometry& p = fit.photometry;
  const std::vector<FlatSample> s = FlatSamples(b, p, o);
  fit.samples = static_cast<int>(s.size());
  if (s.size() < 100) throw Error("white card: too few unclipped pixels for the flat field", Code::kNotFound);
  Eigen::VectorXd x(8);
  x << 0.5 * b.width, 0.5 * b.height, 0, 0, 0, 0, 0, 0;
  std::array<std::vector<double>, 3> by_channel;
  for (const FlatSample& f : s) by_channel[f.channel].push_back(f.value);
  for (int c = 0; c < 3; ++c) {
    std::vector<double>& v = by_channel[c];
    if (v.empty()) throw Error("white card: a colour channel is clipped or dark everywhere", Code::kNotFound);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    x[5 + c] = v[v.size() / 2];
  }
  FlatFunctor fn(s, 0.5 * std::hypot(b.width, b.height));
  Eigen::NumericalDiff<FlatFunctor> numeric(fn);
  Eigen::LevenbergMarquardt<Eigen::NumericalDiff<FlatFunctor>> lm(numeric);
  lm.setMaxfev(2000);
  lm.minimize(x);
  Eigen::VectorXd r(s.size());
  fn(x, r);
  fit.flat_rms = std::sqrt(r.squaredNorm() / s.size());
  p.width = b.width;
  p.height = b.height;
  p.vignetting_centre_px = {x[0], x[1]};
  p.vignetting = {x[2], x[3], x[4]};
  p.white_balance = {x[5] / x[6], 1.0, x[7] / x[6]};
}

}  // namespace

Status PhotometryFitOptions::Check() const {
  if (!(smoothness > 0)) return {Code::kInvalidArgument, "smoothness: must be > 0"};
  if (samples < 50) return {Code::kInvalidArgument, "samples: at least 50"};
  if (stride_px < 1) return {Code::kInvalidArgument, "stride_px: at least 1"};
  if (!(min_code >= 0 && min_code < max_code && max_code <= 255))
    return {Code::kInvalidArgument, "min_code, max_code: 0 <= min < max <= 255"};
  if (min_exposures < 2) return {Code::kInvalidArgument, "min_exposures: at least 2"};
  return Status::Ok();
}

nlohmann::json PhotometryFit::ToJson() const {
  return {{"frames", frames}, {"exposures", exposures}, {"response_rms", response_rms},
          {"flat_rms", flat_rms}, {"samples", samples}};
}

PhotometryFit FitPhotometry(const Dataset& d, const PhotometryFitOptions& o) {
  ThrowIfError(o.Check());
  std::vector<const FrameTag*> frames;
  for (const FrameTag* t : d.Frames(Pass::kCalibration))
    if (t->subject == Subject::kWhiteCard && t->laser.empty()) frames.push_back(t);
  PhotometryFit fit;
  fit.frames = static_cast<int>(frames.size());
  if (frames.empty())
    throw Error(d.dir + ": no white-card frames (a calibration pass with \"subject\": \"white-card\")", Code::kNotFound);
  const Bracket b = ReadBracket(d, frames, o.stride_px);
  fit.exposures = static_cast<int>(b.exposure_us.size());
  if (fit.exposures < o.min_exposures)
    throw Error(d.dir + ": the white card was taken at " + std::to_string(fit.exposures) + " exposure(s); the response needs at least " +
                    std::to_string(o.min_exposures) + " (the pass's \"exposures\")",
                Code::kNotFound);
  fit.photometry.inverse_response = FitInverseResponse(b, o, fit.response_rms);
  FitFlatField(b, fit, o);
  if (Status s = fit.photometry.Check(); !s.ok())
    throw Error("white card: the fitted photometry is not plausible: " + s.message(), Code::kNotFound);
  Log("calibrate")->info("photometry: {} white-card frames at {} exposures, response rms {:.4f}, flat field rms {:.4f}",
                         fit.frames, fit.exposures, fit.response_rms, fit.flat_rms);
  return fit;
}

}  // namespace er
