#pragma once
// Synthetic cell matrices with a known structure, for the tests and bench_eigen until real cells
// exist: M poses of a cell whose appearance is a few smooth shading terms times a texture
// (low rank, like a Lambertian patch), plus narrow moving highlights (sparse specular spikes)
// and sensor noise, on the 0..255 scale.
#include <cstdint>

#include <Eigen/Core>

namespace er {

struct SyntheticCellSpec {
  int poses = 120;              // M: rows, one per pose (table angle 360/M degrees apart)
  int values = 600;             // D: columns (texels and bands)
  int rank = 3;                 // number of smooth shading x texture terms
  int highlights = 1;           // specular lobes that sweep across the cell
  double highlight_gain = 80.0; // peak added by a highlight (0..255 scale)
  double highlight_width_deg = 6.0;  // angular half width of a highlight lobe
  double noise_sigma = 1.0;     // Gaussian sensor noise (0..255 scale)
  bool clamp = true;            // clip to 0..255 as an 8-bit camera would
  std::uint64_t seed = 1;       // same seed, same matrix
};

// The M x D sample matrix described by spec.
Eigen::MatrixXf MakeSyntheticCell(const SyntheticCellSpec& spec);

// Exactly rank r after removing the per-column mean: mean + A (M x r) B (r x D), entries kept
// inside 0..255, no noise. The ground truth for exact-reconstruction tests.
Eigen::MatrixXf MakeLowRankCell(int M, int D, int r, std::uint64_t seed);

}  // namespace er
