// The texture atlas: tiles in range, corners where Uv says, every pixel sampling its own
// triangle, and a texture too small for the mesh refused.
#include <gtest/gtest.h>

#include "common/status.h"
#include "host/export/triangle_atlas.h"

namespace er {
namespace {

TEST(TriangleAtlas, EveryPixelSamplesItsOwnTriangle) {
  const std::size_t faces = 10;  // 4 tiles a row, 16 px each at 64 px
  const TriangleAtlas a(faces, 64);
  EXPECT_EQ(a.tile(), 16);
  std::vector<int> pixels(faces, 0);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      std::size_t f = 0;
      float b1 = 0, b2 = 0;
      if (!a.Sample(x, y, f, b1, b2)) continue;
      ASSERT_LT(f, faces);
      EXPECT_EQ(f, static_cast<std::size_t>(y / 16 * 4 + x / 16));
      EXPECT_GE(b1, 0.0f);
      EXPECT_GE(b2, 0.0f);
      EXPECT_LE(b1 + b2, 1.0f + 1e-6f);
      // The pixel's centre maps back to its own tile through the corners' uv: where it lies
      // inside the triangle it is the point sampled.
      const Eigen::Vector2f u0 = a.Uv(f, 0);
      const Eigen::Vector2f p = (u0 + b1 * (a.Uv(f, 1) - u0) + b2 * (a.Uv(f, 2) - u0)) * 64.0f;
      EXPECT_EQ(static_cast<int>(p.x()) / 16, x / 16);
      EXPECT_EQ(static_cast<int>(p.y()) / 16, y / 16);
      const Eigen::Vector2f centre(x + 0.5f, y + 0.5f);
      const float lx = x % 16 + 0.5f, ly = y % 16 + 0.5f;
      if (lx > 1 && ly > 1 && lx + ly < 15) EXPECT_LT((p - centre).norm(), 1e-4f) << x << "," << y;
      ++pixels[f];
    }
  for (std::size_t f = 0; f < faces; ++f) EXPECT_EQ(pixels[f], 256) << f;  // the whole tile
  // The corners: v0 top-left, v1 top-right, v2 bottom-left of tile 5 (row 1, column 1), 1 px in.
  EXPECT_NEAR(a.Uv(5, 0).x() * 64, 17, 1e-5);
  EXPECT_NEAR(a.Uv(5, 0).y() * 64, 17, 1e-5);
  EXPECT_NEAR(a.Uv(5, 1).x() * 64, 31, 1e-5);
  EXPECT_NEAR(a.Uv(5, 2).y() * 64, 31, 1e-5);
  std::size_t f = 0;
  float b1, b2;
  EXPECT_FALSE(a.Sample(40, 40, f, b1, b2));  // past the last tile (face 10 would be here)
  EXPECT_THROW(TriangleAtlas(100000, 1024), Error);  // 1024 / 317 < 4 px tiles
  EXPECT_THROW(TriangleAtlas(0, 1024), Error);
}

}  // namespace
}  // namespace er
