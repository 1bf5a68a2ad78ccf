#pragma once
// Error of a synthesised image against the real one, over the object's pixels: every pixel the
// synthesis covers and every pixel of the real image above the background level (so pixels the
// mesh misses, or cells left black, count too). Values 0..255, the three RGB channels.
#include <cstdint>

#include "common/image_io.h"
#include "host/synth/render_view.h"

namespace er {

struct ErrorStats {
  std::uint64_t pixels = 0;          // object pixels
  double abs_sum = 0, sq_sum = 0;    // over pixels x 3 channels
  // Breakdown (each also inside the totals above):
  std::uint64_t uncovered = 0;       // object in the real image, background in the synthesis
  double uncovered_abs = 0;
  std::uint64_t silhouette = 0;      // object pixels next to a non-object pixel
  double silhouette_abs = 0;
  std::uint64_t approx = 0;          // drawn from a stand-in row (kPixelApproxRow / kPixelNoCell)
  double approx_abs = 0;

  void Add(const ErrorStats& o);
  double ErrorPerPixel() const { return pixels ? abs_sum / (3.0 * pixels) : 0.0; }
  double PsnrDb() const;
  static double Per(double abs, std::uint64_t n) { return n ? abs / (3.0 * n) : 0.0; }
};

// `background_level`: a real pixel whose largest channel exceeds it is object.
ErrorStats CompareImages(const RgbImage& real, const SynthImage& synth, int background_level = 12);

}  // namespace er
