#pragma once
// A texture atlas of one square tile per triangle, row by row from the top-left: face f's
// corners v0, v1, v2 sit at the tile's top-left, top-right and bottom-left, a gutter pixel in
// from the tile's edge, so barycentrics (b1, b2) of v1 and v2 run along the tile's x and y.
// Every pixel of a tile samples its triangle (pixels past the hypotenuse and in the gutter
// take the nearest point of the triangle), so filtering never mixes two triangles.
#include <cstddef>

#include <Eigen/Core>

namespace er {

class TriangleAtlas {
 public:
  // The largest tiles that fit `faces` tiles into a `size` x `size` texture; throws er::Error
  // when they would be smaller than kMinTilePx.
  TriangleAtlas(std::size_t faces, int size);

  static constexpr int kMinTilePx = 4;
  static constexpr int kGutterPx = 1;

  int size() const { return size_; }
  int tile() const { return tile_; }
  std::size_t faces() const { return faces_; }

  // Texture coordinates (0..1) of corner `corner` of face `face`, origin at the image's top-left
  // corner and v growing down the image (glTF's convention; OBJ's v is 1 - this).
  Eigen::Vector2f Uv(std::size_t face, int corner) const;
  // The face and barycentrics pixel (x, y)'s centre samples; false past the last tile.
  bool Sample(int x, int y, std::size_t& face, float& b1, float& b2) const;

 private:
  std::size_t faces_;
  int size_;
  int per_row_;
  int tile_;
};

}  // namespace er
