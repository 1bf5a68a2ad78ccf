#include "host/export/triangle_atlas.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/status.h"

namespace er {

TriangleAtlas::TriangleAtlas(std::size_t faces, int size) : faces_(faces), size_(size) {
  if (faces == 0) throw Error("texture atlas: the mesh has no triangles");
  per_row_ = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(faces))));
  tile_ = size / per_row_;
  if (tile_ < kMinTilePx)
    throw Error("texture atlas: " + std::to_string(faces) + " triangles need tiles of at least " +
                std::to_string(kMinTilePx) + " px, a texture of " + std::to_string(per_row_ * kMinTilePx) +
                " px or more (asked " + std::to_string(size) + ")");
}

Eigen::Vector2f TriangleAtlas::Uv(std::size_t face, int corner) const {
  const int tx = static_cast<int>(face % per_row_) * tile_, ty = static_cast<int>(face / per_row_) * tile_;
  const float lo = kGutterPx, hi = static_cast<float>(tile_ - kGutterPx);
  const float x = corner == 1 ? hi : lo, y = corner == 2 ? hi : lo;
  return {(tx + x) / static_cast<float>(size_), (ty + y) / static_cast<float>(size_)};
}

bool TriangleAtlas::Sample(int x, int y, std::size_t& face, float& b1, float& b2) const {
  const int col = x / tile_, row = y / tile_;
  if (col >= per_row_) return false;
  face = static_cast<std::size_t>(row) * per_row_ + col;
  if (face >= faces_) return false;
  const float span = static_cast<float>(tile_ - 2 * kGutterPx);
  b1 = std::max(0.0f, (x - col * tile_ + 0.5f - kGutterPx) / span);
  b2 = std::max(0.0f, (y - row * tile_ + 0.5f - kGutterPx) / span);
  if (b1 + b2 > 1.0f) {
    // The nearest point of the hypotenuse b1 + b2 = 1 (kept within its ends).
    const float d = (b1 + b2 - 1.0f) / 2.0f;
    b1 = std::clamp(b1 - d, 0.0f, 1.0f);
    b2 = 1.0f - b1;
  }
  return true;
}

}  // namespace er
