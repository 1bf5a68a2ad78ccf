#pragma once
// The paint of a loaded OBJ: its diffuse texture (a PNG) looked up through the texture
// coordinates of each triangle corner, or the material's flat colour where there are none.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"
#include "hal/sim/scene_texture.h"

namespace er::hal::sim {

// A linear-RGB float image, row 0 at the top.
struct TextureImage {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> texels;
  // Bilinear, wrapping; (s, t) as in OBJ: t = 0 at the bottom row.
  Eigen::Vector3f Sample(float s, float t) const;
};

// Reads an 8-bit PNG through libpng's simplified API and undoes the sRGB encoding.
Status ReadPngTexture(const std::string& path, TextureImage& out);

class ImageTexture final : public SurfaceTexture {
 public:
  // corner_uvs: three per face (NaN where a face has none); face_colours: one per face (linear).
  ImageTexture(TextureImage image, std::vector<Eigen::Vector2f> corner_uvs,
               std::vector<Eigen::Vector3f> face_colours)
      : image_(std::move(image)), corner_uvs_(std::move(corner_uvs)), face_colours_(std::move(face_colours)) {}

  Eigen::Vector3f AlbedoAt(int face, float b1, float b2, const Eigen::Vector3f& p) const override;

 private:
  TextureImage image_;
  std::vector<Eigen::Vector2f> corner_uvs_;
  std::vector<Eigen::Vector3f> face_colours_;
};

}  // namespace er::hal::sim
