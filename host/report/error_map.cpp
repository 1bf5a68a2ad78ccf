#include "host/report/error_map.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "common/status.h"

namespace er {

void HeatColour(double t, std::uint8_t rgb[3]) {
  t = std::clamp(t, 0.0, 1.0);
  // black -> red -> yellow -> white in equal thirds.
  const double r = std::clamp(3 * t, 0.0, 1.0), g = std::clamp(3 * t - 1, 0.0, 1.0), b = std::clamp(3 * t - 2, 0.0, 1.0);
  rgb[0] = static_cast<std::uint8_t>(std::lround(255 * r));
  rgb[1] = static_cast<std::uint8_t>(std::lround(255 * g));
  rgb[2] = static_cast<std::uint8_t>(std::lround(255 * b));
}

RgbImage ErrorHeatMap(const RgbImage& a, const RgbImage& b, double full_scale) {
  if (a.width != b.width || a.height != b.height)
    throw Error("error map: images of different sizes", Code::kInvalidArgument);
  RgbImage out;
  out.width = a.width;
  out.height = a.height;
  out.data.resize(a.data.size());
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const std::uint8_t *p = a.At(x, y), *q = b.At(x, y);
      const double e = (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2])) / 3.0;
      HeatColour(e / full_scale, out.At(x, y));
    }
  return out;
}

RgbImage SideBySide(const std::vector<const RgbImage*>& images, int gap) {
  RgbImage out;
  for (const RgbImage* i : images) {
    out.width += i->width + (out.width ? gap : 0);
    out.height = std::max(out.height, i->height);
  }
  out.data.assign(static_cast<std::size_t>(out.width) * out.height * 3, 0);
  int x0 = 0;
  for (const RgbImage* i : images) {
    for (int y = 0; y < i->height; ++y) std::copy_n(i->At(0, y), i->width * 3, out.At(x0, y));
    x0 += i->width + gap;
  }
  return out;
}

RgbImage HeatLegend(int width, int height) {
  RgbImage out;
  out.width = width;
  out.height = height;
  out.data.resize(static_cast<std::size_t>(width) * height * 3);
  for (int x = 0; x < width; ++x)
    for (int y = 0; y < height; ++y) HeatColour(width > 1 ? x / (width - 1.0) : 0, out.At(x, y));
  return out;
}

}  // namespace er
