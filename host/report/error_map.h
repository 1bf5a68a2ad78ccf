#pragma once
// Pictures for the report: a heat map of the absolute error between two images, and images
// placed side by side.
#include <vector>

#include "common/image_io.h"

namespace er {

// Per pixel the mean |a - b| over RGB through a black-red-yellow-white ramp, full scale at
// `full_scale` (0..255 units). Sizes must match (throws er::Error).
RgbImage ErrorHeatMap(const RgbImage& a, const RgbImage& b, double full_scale = 32.0);
// The ramp itself (0..1 -> colour), for the legend.
void HeatColour(double t, std::uint8_t rgb[3]);
// Images left to right on black with `gap` pixels between them, top-aligned.
RgbImage SideBySide(const std::vector<const RgbImage*>& images, int gap = 4);
// A horizontal colour bar of the ramp (width x height).
RgbImage HeatLegend(int width, int height);

}  // namespace er
