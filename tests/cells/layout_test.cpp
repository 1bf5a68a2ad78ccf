// The cell grid, its interpolation, YCrCb and the 4:1:1 layout on a triangle.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "host/cells/cell_layout.h"
#include "host/cells/ycrcb.h"

namespace er {
namespace {

TEST(CellLayout, TexelsAreInsideAndIndexedOnce) {
  for (int S = 1; S <= 12; ++S) {
    const CellLayout L{S, ChromaLayout::k411};
    std::set<int> seen, blocks;
    for (int i = 0; i < S; ++i)
      for (int j = 0; j < S - i; ++j) {
        const float b1 = L.TexelB1(i), b2 = L.TexelB1(j);
        EXPECT_GT(b1, 0.0f);
        EXPECT_GT(b2, 0.0f);
        EXPECT_LT(b1 + b2, 1.0f);
        seen.insert(CellLayout::Index(i, j, S));
        blocks.insert(L.BlockOf(i, j));
      }
    EXPECT_EQ(static_cast<int>(seen.size()), L.texels());
    EXPECT_EQ(*seen.rbegin(), L.texels() - 1);
    // Every block holds at least one texel, and there are about a quarter as many.
    EXPECT_EQ(static_cast<int>(blocks.size()), L.blocks()) << "S = " << S;
    EXPECT_EQ(L.dims(), L.texels() + 2 * L.blocks());
  }
}

TEST(CellLayout, BilinearReproducesLinearFunctionsInside) {
  const int S = 8;
  const CellLayout L{S, ChromaLayout::k444};
  std::vector<float> f(L.texels());
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S - i; ++j) f[CellLayout::Index(i, j, S)] = 3.0f + 2.0f * L.TexelB1(i) - 5.0f * L.TexelB1(j);
  for (float b1 = 0.05f; b1 < 0.6f; b1 += 0.07f)
    for (float b2 = 0.05f; b1 + b2 < 0.7f; b2 += 0.05f) {
      const GridWeights w = L.LumaWeights(b1, b2);
      float v = 0, sum = 0;
      for (int k = 0; k < w.count; ++k) v += w.weight[k] * f[w.index[k]], sum += w.weight[k];
      EXPECT_NEAR(sum, 1.0f, 1e-5f);
      EXPECT_NEAR(v, 3.0f + 2.0f * b1 - 5.0f * b2, 1e-4f) << b1 << " " << b2;
    }
  // At the corners and on the hypotenuse the weights still sum to 1.
  for (auto [b1, b2] : {std::pair{0.0f, 0.0f}, {1.0f, 0.0f}, {0.0f, 1.0f}, {0.5f, 0.5f}}) {
    const GridWeights w = L.LumaWeights(b1, b2);
    float sum = 0;
    for (int k = 0; k < w.count; ++k) sum += w.weight[k];
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
  }
}

TEST(YCrCb, RoundTrip) {
  double worst = 0;
  for (int r = 0; r < 256; r += 15)
    for (int g = 0; g < 256; g += 15)
      for (int b = 0; b < 256; b += 15) {
        const YCrCb c = RgbToYCrCb(r, g, b);
        EXPECT_GE(c.y, -1e-3f);
        EXPECT_LE(c.y, 255.001f);
        float rgb[3];
        YCrCbToRgb(c.y, c.cr, c.cb, rgb);
        worst = std::max({worst, std::abs(rgb[0] - r) * 1.0, std::abs(rgb[1] - g) * 1.0, std::abs(rgb[2] - b) * 1.0});
      }
  EXPECT_LT(worst, 0.01);
}

// 4:1:1 round trip: a colour field on the triangle, its cell row (Y per texel, chroma block
// means), then the colour looked up at each texel as synthesis does. Luma is exact at the
// texels; chroma carries the subsampling error, bounded for a smooth field by its variation over
// a block (slope 60 per unit barycentric, block ~ 2 / S: ~ 10 levels at the worst corner).
TEST(YCrCb, Chroma411RoundTripErrorIsBounded) {
  const int S = 12;
  const CellLayout L{S, ChromaLayout::k411};
  const int N = L.texels(), B = L.blocks();
  auto field = [](float b1, float b2, float rgb[3]) {
    rgb[0] = 120 + 60 * b1 + 10 * std::sin(3 * b2);
    rgb[1] = 90 + 40 * b2;
    rgb[2] = 60 + 50 * b1 * b2 + 20 * b2;
  };
  std::vector<float> row(L.dims(), 0.0f), cnt(B, 0.0f);
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S - i; ++j) {
      float rgb[3];
      field(L.TexelB1(i), L.TexelB1(j), rgb);
      const YCrCb c = RgbToYCrCb(rgb[0], rgb[1], rgb[2]);
      row[CellLayout::Index(i, j, S)] = c.y;
      const int b = L.BlockOf(i, j);
      row[N + b] += c.cr, row[N + B + b] += c.cb, cnt[b] += 1;
    }
  for (int b = 0; b < B; ++b) row[N + b] /= cnt[b], row[N + B + b] /= cnt[b];
  double sum = 0, worst = 0;
  int n = 0;
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S - i; ++j) {
      const float b1 = L.TexelB1(i), b2 = L.TexelB1(j);
      const GridWeights wy = L.LumaWeights(b1, b2), wc = L.ChromaWeights(b1, b2);
      float Y = 0, Cr = 0, Cb = 0;
      for (int k = 0; k < wy.count; ++k) Y += wy.weight[k] * row[wy.index[k]];
      for (int k = 0; k < wc.count; ++k) Cr += wc.weight[k] * row[N + wc.index[k]], Cb += wc.weight[k] * row[N + B + wc.index[k]];
      float want[3], got[3];
      field(b1, b2, want);
      YCrCbToRgb(Y, Cr, Cb, got);
      for (int k = 0; k < 3; ++k) {
        const double e = std::abs(got[k] - want[k]);
        sum += e, worst = std::max(worst, e), ++n;
      }
    }
  EXPECT_LT(sum / n, 1.0);
  EXPECT_LT(worst, 6.0);
  // And 4:4:4 is exact at the texels.
  const CellLayout F{S, ChromaLayout::k444};
  EXPECT_EQ(F.blocks(), F.texels());
}

}  // namespace
}  // namespace er
