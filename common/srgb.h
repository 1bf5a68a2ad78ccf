#pragma once
// The 8-bit sRGB transfer (the encoding of a camera's frames and of the simulator's) and its
// inverse: 0..255 code values <-> 0..1 linear light.
#include <algorithm>
#include <cmath>

namespace er {

inline float SrgbToLinear255(float v) {
  v /= 255.0f;
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

inline float LinearToSrgb255(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return 255.0f * (c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f);
}

}  // namespace er
