#include "host/eigen/synthetic_cells.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace er {

Eigen::MatrixXf MakeSyntheticCell(const SyntheticCellSpec& s) {
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int M = s.poses, D = s.values;
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(M, D);
  // Shading terms: smooth in the table angle (a light direction seen from a turning patch).
  for (int j = 0; j < s.rank; ++j) {
    const double phase = 2 * std::numbers::pi * u01(rng);
    const double freq = 1.0 + j;
    const double weight = (j == 0 ? 1.0 : 0.4 / j);
    Eigen::VectorXd texture(D);
    for (int d = 0; d < D; ++d) texture(d) = 40.0 + 120.0 * u01(rng);
    for (int m = 0; m < M; ++m) {
      const double a = 2 * std::numbers::pi * m / M;
      const double shade = weight * std::max(0.05, 0.55 + 0.45 * std::cos(freq * a + phase));
      X.row(m) += shade * texture.transpose();
    }
  }
  // Highlights: each texel's lobe peaks at a slightly different angle, so the spike moves across
  // the cell as the table turns and is not low rank.
  for (int h = 0; h < s.highlights; ++h) {
    const double centre = 360.0 * u01(rng);
    const double drift = 4.0 + 8.0 * u01(rng);  // degrees of peak shift across the cell
    for (int d = 0; d < D; ++d) {
      const double peak = centre + drift * d / std::max(1, D - 1);
      for (int m = 0; m < M; ++m) {
        double delta = std::fmod(360.0 * m / M - peak + 540.0, 360.0) - 180.0;
        const double z = delta / s.highlight_width_deg;
        if (std::abs(z) < 4) X(m, d) += s.highlight_gain * std::exp(-0.5 * z * z * 4);
      }
    }
  }
  for (int m = 0; m < M; ++m)
    for (int d = 0; d < D; ++d) {
      double v = X(m, d) + s.noise_sigma * gauss(rng);
      X(m, d) = s.clamp ? std::clamp(v, 0.0, 255.0) : v;
    }
  return X.cast<float>();
}

Eigen::MatrixXf MakeLowRankCell(int M, int D, int r, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd A(M, r), B(r, D);
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < r; ++j) A(i, j) = u(rng);
  for (int j = 0; j < r; ++j)
    for (int d = 0; d < D; ++d) B(j, d) = u(rng);
  Eigen::MatrixXd X = A * B;
  // Scale into +-60 around per-column means in 80..170: never clipped, so the rank is exact.
  X *= 60.0 / std::max(1e-12, X.cwiseAbs().maxCoeff());
  for (int d = 0; d < D; ++d) X.col(d).array() += 125.0 + 45.0 * u(rng);
  return X.cast<float>();
}

}  // namespace er
