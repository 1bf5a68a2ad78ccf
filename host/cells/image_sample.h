#pragma once
// Bilinear sampling of an 8-bit RGB image at a continuous pixel position (pixel (x, y) covers
// [x, x+1) x [y, y+1), its centre at x + 0.5), clamped at the border.
#include <algorithm>
#include <cmath>

#include "common/image_io.h"

namespace er {

inline void SampleBilinear(const RgbImage& img, float px, float py, float out[3]) {
  const float x = px - 0.5f, y = py - 0.5f;
  const float xf = std::floor(x), yf = std::floor(y);
  const float fx = x - xf, fy = y - yf;
  const int x0 = std::clamp(static_cast<int>(xf), 0, img.width - 1);
  const int x1 = std::clamp(static_cast<int>(xf) + 1, 0, img.width - 1);
  const int y0 = std::clamp(static_cast<int>(yf), 0, img.height - 1);
  const int y1 = std::clamp(static_cast<int>(yf) + 1, 0, img.height - 1);
  const std::uint8_t *a = img.At(x0, y0), *b = img.At(x1, y0), *c = img.At(x0, y1), *d = img.At(x1, y1);
  for (int k = 0; k < 3; ++k)
    out[k] = (1 - fy) * ((1 - fx) * a[k] + fx * b[k]) + fy * ((1 - fx) * c[k] + fx * d[k]);
}

}  // namespace er
