#ifdef ER_HAVE_EMBREE  // built with the renderer (see hal/CMakeLists.txt)
#include "hal/sim/obj_loader_texture.h"

#include <png.h>

#include <array>
#include <cmath>
#include <cstring>

namespace er::hal::sim {
namespace {

float SrgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace

Status ReadPngTexture(const std::string& path, TextureImage& out) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    return {Code::kNotFound, "texture " + path + ": " + image.message};
  image.format = PNG_FORMAT_RGB;
  std::vector<png_byte> bytes(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, bytes.data(), 0, nullptr)) {
    png_image_free(&image);
    return {Code::kDataLoss, "texture " + path + ": " + image.message};
  }
  std::array<float, 256> lut;
  for (int i = 0; i < 256; ++i) lut[i] = SrgbToLinear(i / 255.0f);
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.texels.resize(static_cast<std::size_t>(out.width) * out.height);
  for (std::size_t i = 0; i < out.texels.size(); ++i)
    out.texels[i] = {lut[bytes[3 * i]], lut[bytes[3 * i + 1]], lut[bytes[3 * i + 2]]};
  return Status::Ok();
}

Eigen::Vector3f TextureImage::Sample(float s, float t) const {
  if (width == 0 || height == 0) return {0.7f, 0.7f, 0.7f};
  const float x = (s - std::floor(s)) * width - 0.5f;
  const float y = (1.0f - (t - std::floor(t))) * height - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  auto at = [&](int i, int j) -> const Eigen::Vector3f& {
    i = ((i % width) + width) % width;
    j = ((j % height) + height) % height;
    return texels[static_cast<std::size_t>(j) * width + i];
  };
  const int i = static_cast<int>(fx), j = static_cast<int>(fy);
  return (1 - ay) * ((1 - ax) * at(i, j) + ax * at(i + 1, j)) +
         ay * ((1 - ax) * at(i, j + 1) + ax * at(i + 1, j + 1));
}

Eigen::Vector3f ImageTexture::AlbedoAt(int face, float b1, float b2, const Eigen::Vector3f&) const {
  const std::size_t c = static_cast<std::size_t>(face) * 3;
  if (image_.width == 0 || c + 2 >= corner_uvs_.size() || std::isnan(corner_uvs_[c].x()))
    return face_colours_[face];
  const Eigen::Vector2f uv =
      (1 - b1 - b2) * corner_uvs_[c] + b1 * corner_uvs_[c + 1] + b2 * corner_uvs_[c + 2];
  return image_.Sample(uv.x(), uv.y());
}

}  // namespace er::hal::sim
#endif  // ER_HAVE_EMBREE
