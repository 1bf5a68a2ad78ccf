#include "host/cells/cell_layout.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "common/status.h"

namespace er {

const char* ChromaLayoutName(ChromaLayout c) { return c == ChromaLayout::k411 ? "411" : "444"; }

ChromaLayout ParseChromaLayout(const char* s) {
  if (std::strcmp(s, "411") == 0) return ChromaLayout::k411;
  if (std::strcmp(s, "444") == 0) return ChromaLayout::k444;
  throw Error(std::string("chroma layout '") + s + "': expected 411 or 444");
}

GridWeights TriGridBilinear(float u, float v, int n) {
  GridWeights w;
  const float last = static_cast<float>(n - 1);
  u = std::clamp(u, 0.0f, last);
  v = std::clamp(v, 0.0f, last);
  if (u + v > last) {  // beyond the hypotenuse: back onto it, so (i0, j0) is always a grid point
    const float s = last / (u + v);
    u *= s;
    v *= s;
  }
  const int i0 = std::min(static_cast<int>(u), n - 1), j0 = std::min(static_cast<int>(v), n - 1);
  const float fu = u - static_cast<float>(i0), fv = v - static_cast<float>(j0);
  const int di[4] = {0, 1, 0, 1}, dj[4] = {0, 0, 1, 1};
  const float wt[4] = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
  float sum = 0;
  for (int c = 0; c < 4; ++c) {
    const int i = i0 + di[c], j = j0 + dj[c];
    if (i + j > n - 1 || wt[c] <= 0.0f) continue;
    w.index[w.count] = CellLayout::Index(i, j, n);
    w.weight[w.count] = wt[c];
    sum += wt[c];
    ++w.count;
  }
  if (w.count == 0 || sum <= 0) {
    w.count = 1;
    w.index[0] = CellLayout::Index(i0, j0, n);
    w.weight[0] = 1.0f;
    return w;
  }
  for (int c = 0; c < w.count; ++c) w.weight[c] /= sum;
  return w;
}

GridWeights CellLayout::LumaWeights(float b1, float b2) const {
  const float s = static_cast<float>(S);
  return TriGridBilinear(b1 * s - 1.0f / 3.0f, b2 * s - 1.0f / 3.0f, S);
}

GridWeights CellLayout::ChromaWeights(float b1, float b2) const {
  const float s = static_cast<float>(S);
  const float u = b1 * s - 1.0f / 3.0f, v = b2 * s - 1.0f / 3.0f;
  if (chroma == ChromaLayout::k444) return TriGridBilinear(u, v, S);
  return TriGridBilinear((u - 0.5f) * 0.5f, (v - 0.5f) * 0.5f, chroma_side());
}

}  // namespace er
