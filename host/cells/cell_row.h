#pragma once
// Filling one cell row [Y(N), Cr(B), Cb(B)] from the visible texels of a frame, for both kinds
// of cell (warp_triangle.cpp, warp_chart.cpp): Y per texel, chroma averaged per block.
#include <cstdint>
#include <vector>

#include "host/cells/ycrcb.h"

namespace er {

// One visible texel of colour `rgb` (0..255): its Y, and its share of its block's chroma.
inline void AddTexel(std::vector<float>& row, std::vector<std::uint8_t>& known, float* block_count, int N, int B,
                     int texel, int block, const float rgb[3]) {
  const YCrCb ycc = RgbToYCrCb(rgb[0], rgb[1], rgb[2]);
  row[texel] = ycc.y;
  known[texel] = 1;
  row[N + block] += ycc.cr;
  row[N + B + block] += ycc.cb;
  block_count[block] += 1.0f;
}

// The blocks' chroma sums to means; a block that saw a texel is known.
inline void FinishChroma(std::vector<float>& row, std::vector<std::uint8_t>& known, const float* block_count, int N,
                         int B) {
  for (int b = 0; b < B; ++b) {
    if (block_count[b] <= 0) continue;
    row[N + b] /= block_count[b];
    row[N + B + b] /= block_count[b];
    known[N + b] = known[N + B + b] = 1;
  }
}

}  // namespace er
