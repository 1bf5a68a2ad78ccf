#pragma once
// Converts a camera's native frame to the packed RGB24 the dataset stores, for any backend
// (V4L2 and libcamera deliver YUYV, BGR24 or MJPG when the device offers no RGB24).
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"

namespace er::hal {

// How a YUV frame encodes colour: the matrix from R'G'B' to Y'CbCr and whether Y' spans 16..235
// (chroma 16..240) or the whole 0..255. V4L2 reports both per format (ycbcr_enc, quantization).
enum class YuvMatrix { kBt601, kBt709, kBt2020 };
enum class YuvRange { kLimited, kFull };
struct YuvEncoding {
  YuvMatrix matrix = YuvMatrix::kBt601;
  YuvRange range = YuvRange::kLimited;
};

// A native frame as the device left it.
struct NativeImage {
  std::span<const std::uint8_t> bytes;  // bytesused for compressed formats
  std::string format;                   // "RGB24" | "BGR24" | "YUYV" | "MJPG"
  int width = 0;
  int height = 0;
  int stride = 0;                       // bytes per row; 0: packed (ignored for MJPG)
  YuvEncoding yuv;                      // YUYV only
};

// The formats ToRgb24 can convert, in the order a backend prefers them when the configured
// one is not offered (no conversion, cheap conversion, decoding).
const std::vector<std::string>& ConvertibleFormats();
bool CanConvert(const std::string& format);

// Writes width*height*3 bytes. `gains` (R, G, B) are applied after conversion when not all 1:
// the white balance a device cannot apply itself.
Status ToRgb24(const NativeImage& in, std::vector<std::uint8_t>& out,
               const std::array<double, 3>& gains = {1, 1, 1});

}  // namespace er::hal
