#pragma once
// Bilinear sampling of an 8-bit RGB image at a continuous pixel position (pixel (x, y) covers
// [x, x+1) x [y, y+1), its centre at x + 0.5), clamped at the border.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "common/image_io.h"

namespace er {

// The Catmull-Rom cubic's weight at distance t (the image samples below and chart cells' texel
// filter, chart_atlas.cpp).
template <class T>
T CatmullRom(T t) {
  t = std::abs(t);
  return t < 1 ? T(1.5) * t * t * t - T(2.5) * t * t + 1
               : t < 2 ? T(-0.5) * t * t * t + T(2.5) * t * t - 4 * t + 2 : T(0);
}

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

// sRGB 0..255 <-> linear 0..1 (the camera integrates a pixel in linear light).
inline float SrgbLevelToLinear(int v) {
  static const auto table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t[i] = static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return t;
  }();
  return table[static_cast<std::size_t>(std::clamp(v, 0, 255))];
}
inline float LinearToSrgbLevel(float v) {
  v = std::clamp(v, 0.0f, 1.0f);
  return 255.0f * (v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f);
}

// Bilinear sampling of the object's own colour where the image mixes it with a black background:
// `coverage` (W x H, coverage_mask.h) is the fraction of each pixel the object covers. Pixels it
// covers fully count as they are; partly covered ones are un-mixed (linear value / coverage) and
// weighted by their coverage; uncovered ones not at all. With no covered neighbour at all, the
// plain bilinear value.
inline void SampleBilinearCovered(const RgbImage& img, const std::vector<float>& coverage, float px, float py,
                                  float out[3]) {
  const float x = px - 0.5f, y = py - 0.5f;
  const float xf = std::floor(x), yf = std::floor(y);
  const float fx = x - xf, fy = y - yf;
  const int xs[2] = {std::clamp(static_cast<int>(xf), 0, img.width - 1),
                     std::clamp(static_cast<int>(xf) + 1, 0, img.width - 1)};
  const int ys[2] = {std::clamp(static_cast<int>(yf), 0, img.height - 1),
                     std::clamp(static_cast<int>(yf) + 1, 0, img.height - 1)};
  const float wx[2] = {1 - fx, fx}, wy[2] = {1 - fy, fy};
  bool all_full = true;
  for (int b = 0; b < 2; ++b)
    for (int a = 0; a < 2; ++a) all_full &= coverage[static_cast<std::size_t>(ys[b]) * img.width + xs[a]] >= 1.0f;
  if (all_full) {
    SampleBilinear(img, px, py, out);
    return;
  }
  float sum[3] = {0, 0, 0}, wsum = 0;
  for (int b = 0; b < 2; ++b)
    for (int a = 0; a < 2; ++a) {
      const float c = coverage[static_cast<std::size_t>(ys[b]) * img.width + xs[a]];
      const float w = wx[a] * wy[b] * c;
      if (!(w > 0)) continue;
      const std::uint8_t* p = img.At(xs[a], ys[b]);
      for (int k = 0; k < 3; ++k)
        sum[k] += w * (c >= 1.0f ? static_cast<float>(p[k]) : LinearToSrgbLevel(SrgbLevelToLinear(p[k]) / c));
      wsum += w;
    }
  if (!(wsum > 0)) {
    SampleBilinear(img, px, py, out);
    return;
  }
  for (int k = 0; k < 3; ++k) out[k] = sum[k] / wsum;
}

// Catmull-Rom bicubic sampling (chart cells: a texel grid near the pixels' own spacing loses
// much less to a cubic than to a bilinear filter, docs/cells.md). Where any of the 16 pixels is
// not wholly the object's (coverage < 1), the covered bilinear sample instead: a cubic's negative
// lobes do not mix with the un-mixing's weights.
inline void SampleCubicCovered(const RgbImage& img, const std::vector<float>* coverage, float px, float py,
                               float out[3]) {
  const float x = px - 0.5f, y = py - 0.5f;
  const float xf = std::floor(x), yf = std::floor(y);
  const int xi = static_cast<int>(xf), yi = static_cast<int>(yf);
  if (xi < 1 || yi < 1 || xi + 2 >= img.width || yi + 2 >= img.height) {
    if (coverage)
      SampleBilinearCovered(img, *coverage, px, py, out);
    else
      SampleBilinear(img, px, py, out);
    return;
  }
  if (coverage)
    for (int j = -1; j <= 2; ++j)
      for (int i = -1; i <= 2; ++i)
        if ((*coverage)[static_cast<std::size_t>(yi + j) * img.width + (xi + i)] < 1.0f) {
          SampleBilinearCovered(img, *coverage, px, py, out);
          return;
        }
  float wx[4], wy[4];
  for (int q = 0; q < 4; ++q)
    wx[q] = CatmullRom(x - xf - static_cast<float>(q - 1)), wy[q] = CatmullRom(y - yf - static_cast<float>(q - 1));
  float sum[3] = {0, 0, 0};
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const std::uint8_t* p = img.At(xi + i - 1, yi + j - 1);
      const float w = wx[i] * wy[j];
      for (int k = 0; k < 3; ++k) sum[k] += w * static_cast<float>(p[k]);
    }
  for (int k = 0; k < 3; ++k) out[k] = std::clamp(sum[k], 0.0f, 255.0f);
}

}  // namespace er
