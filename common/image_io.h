#pragma once
// 8-bit RGB images as PNG (through OpenCV, so only in the host build).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"

namespace er {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  // width * height * 3, row-major, R G B
  std::uint8_t* At(int x, int y) { return data.data() + (static_cast<std::size_t>(y) * width + x) * 3; }
  const std::uint8_t* At(int x, int y) const {
    return data.data() + (static_cast<std::size_t>(y) * width + x) * 3;
  }
};

std::vector<std::uint8_t> EncodePng(const RgbImage& img);
// PNG written atomically.
Status WritePng(const std::string& path, const RgbImage& img);
// RGBA for transparent backgrounds: `alpha` has width*height entries.
Status WritePngRgba(const std::string& path, const RgbImage& img,
                    std::span<const std::uint8_t> alpha);
Status ReadPng(const std::string& path, RgbImage& out);

}  // namespace er
