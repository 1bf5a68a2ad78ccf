#pragma once
// The synthesised colour of a model's cells for one view (the paper's Eq. 15): each needed cell's
// row R = g V^T + mean from the view's coefficients, chart rows extended by their rims, then Y,
// Cr, Cb interpolated at a point of a triangle and turned into RGB. RenderView draws through it;
// a texture bake samples it on a texel grid.
#include <cstdint>
#include <vector>

#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"

namespace er {

class CellColours {
 public:
  // `need[c]` != 0: model cell c is drawn (one entry per model cell); its row comes from
  // `coefficients`, for the cells of light `light_id` (-1: the model's first). Throws er::Error
  // on an unknown light or a coefficient row of the wrong length.
  CellColours(const SynthModel& m, const CoefficientSource& coefficients, int light_id,
              std::vector<std::uint8_t> need, int threads);

  // The cells textured by `faces` (>= 0 entries, -1 ignored) under light `light_id`.
  static std::vector<std::uint8_t> CellsOfFaces(const SynthModel& m, int light_id,
                                                const std::vector<std::int32_t>& faces);

  // RGB (floats in 0..255) at barycentrics (b1, b2) of face `f`; `source` is kPixelOwnRow,
  // kPixelApproxRow, or kPixelNoCell (black) when the face has no cell or its cell no row.
  void Colour(std::int32_t f, float b1, float b2, float rgb[3], std::uint8_t& source) const;

 private:
  const SynthModel& m_;
  const std::vector<std::int32_t>& cell_of_face_;
  std::vector<std::size_t> offset_;    // into rows_, per cell
  std::vector<float> rows_;
  std::vector<std::uint8_t> state_;    // 0 none, 1 own, 2 approximate
  std::vector<std::size_t> ext_;       // into ext_rows_, per cell (chart cells)
  std::vector<float> ext_rows_;
};

}  // namespace er
