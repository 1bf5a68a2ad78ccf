#pragma once
// The normalised cell: one fixed right triangle of texels per mesh triangle (the paper's section
// 2.2). A triangle (v0, v1, v2) with barycentrics (b1, b2) of v1 and v2 (Embree's u, v) is cut into
// S x S sub-triangles; texel (i, j), i + j < S, sits at the centroid of the upright sub-triangle
// with corner (i, j):  b1 = (i + 1/3) / S,  b2 = (j + 1/3) / S  (always strictly inside). There are
// N = S (S + 1) / 2 texels, stored row by row: index(i, j) = i S - i (i - 1) / 2 + j.
//
// Chroma 4:1:1 on the triangle: Y per texel; Cr and Cb once per 2 x 2 block of texels
// (i / 2, j / 2). The blocks form the same kind of triangle grid with Sc = ceil(S / 2) on a side
// (a block on the hypotenuse holds the 1 to 3 texels of its four that lie inside the triangle), so
// B = Sc (Sc + 1) / 2 values per band and about a quarter of N. A block's value is the mean of its
// texels; in the texel grid its centre is taken at (2I + 1/2, 2J + 1/2). With 4:4:4 a block is one
// texel (Sc = S). A cell row (one pose) is the paper's Eq. 8 vector:
//   [ Y(texel 0 .. N-1), Cr(block 0 .. B-1), Cb(block 0 .. B-1) ],  D = N + 2 B values.
#include <array>
#include <cstdint>

namespace er {

enum class ChromaLayout : std::uint8_t {
  k411 = 0,  // Cr, Cb per 2 x 2 texel block (the paper)
  k444 = 1,  // Cr, Cb per texel (for measuring what subsampling costs)
};
const char* ChromaLayoutName(ChromaLayout c);   // "411" | "444"
ChromaLayout ParseChromaLayout(const char* s);  // throws er::Error

// Up to four grid points and their weights (summing to 1).
struct GridWeights {
  int count = 0;
  std::array<int, 4> index{};
  std::array<float, 4> weight{};
};

// Bilinear weights on a triangle grid of n points on a side at continuous grid coordinates
// (u, v) (point (i, j) is at (i, j)); points outside the grid are dropped and the rest
// renormalised, coordinates beyond the grid are pulled back onto it.
GridWeights TriGridBilinear(float u, float v, int n);

struct CellLayout {
  int S = 1;                               // texels on a side
  ChromaLayout chroma = ChromaLayout::k411;

  static int Count(int n) { return n * (n + 1) / 2; }
  static int Index(int i, int j, int n) { return i * n - i * (i - 1) / 2 + j; }

  int texels() const { return Count(S); }
  int chroma_side() const { return chroma == ChromaLayout::k411 ? (S + 1) / 2 : S; }
  int blocks() const { return Count(chroma_side()); }
  int dims() const { return texels() + 2 * blocks(); }
  // Block index of texel (i, j).
  int BlockOf(int i, int j) const {
    return chroma == ChromaLayout::k411 ? Index(i / 2, j / 2, chroma_side()) : Index(i, j, S);
  }
  // Barycentrics (b1, b2) of texel (i, j).
  float TexelB1(int i) const { return (static_cast<float>(i) + 1.0f / 3.0f) / static_cast<float>(S); }
  // Interpolation weights of the Y texels / chroma blocks at barycentrics (b1, b2).
  GridWeights LumaWeights(float b1, float b2) const;
  GridWeights ChromaWeights(float b1, float b2) const;
};

}  // namespace er
