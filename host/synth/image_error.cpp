#include "host/synth/image_error.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace er {

void ErrorStats::Add(const ErrorStats& o) {
  pixels += o.pixels, abs_sum += o.abs_sum, sq_sum += o.sq_sum;
  uncovered += o.uncovered, uncovered_abs += o.uncovered_abs;
  silhouette += o.silhouette, silhouette_abs += o.silhouette_abs;
  approx += o.approx, approx_abs += o.approx_abs;
}

double ErrorStats::PsnrDb() const {
  if (pixels == 0) return 0.0;
  const double mse = sq_sum / (3.0 * pixels);
  return mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

ErrorStats CompareImages(const RgbImage& real, const SynthImage& synth, int background_level) {
  if (real.width != synth.rgb.width || real.height != synth.rgb.height)
    throw Error("CompareImages: images of different sizes");
  const int W = real.width, H = real.height;
  std::vector<std::uint8_t> object(static_cast<std::size_t>(W) * H, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * W + x;
      const std::uint8_t* r = real.At(x, y);
      object[p] = synth.alpha[p] > 0 || std::max({r[0], r[1], r[2]}) > background_level;
    }
  ErrorStats s;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * W + x;
      if (!object[p]) continue;
      const std::uint8_t *r = real.At(x, y), *q = synth.rgb.At(x, y);
      double a = 0, sq = 0;
      for (int k = 0; k < 3; ++k) {
        const double d = static_cast<double>(q[k]) - r[k];
        a += std::abs(d), sq += d * d;
      }
      ++s.pixels, s.abs_sum += a, s.sq_sum += sq;
      if (synth.alpha[p] == 0) ++s.uncovered, s.uncovered_abs += a;
      if (synth.source[p] == kPixelApproxRow || synth.source[p] == kPixelNoCell) ++s.approx, s.approx_abs += a;
      bool edge = x == 0 || y == 0 || x == W - 1 || y == H - 1;
      if (!edge) edge = !object[p - 1] || !object[p + 1] || !object[p - W] || !object[p + W];
      if (edge) ++s.silhouette, s.silhouette_abs += a;
    }
  return s;
}

}  // namespace er
