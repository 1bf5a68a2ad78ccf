#include "hal/drivers/pixel_convert.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#if __has_include(<jpeglib.h>)
#include <jpeglib.h>
#define ER_TEST_JPEG 1
#endif

namespace er::hal {
namespace {

// BT.601 limited range in floating point: the reference the integer conversion must match.
std::array<double, 3> RefRgb(int y, int u, int v) {
  const double c = 1.164383 * (y - 16), d = u - 128.0, e = v - 128.0;
  auto cl = [](double x) { return std::clamp(x, 0.0, 255.0); };
  return {cl(c + 1.596027 * e), cl(c - 0.391762 * d - 0.812968 * e), cl(c + 2.017232 * d)};
}

TEST(PixelConvert, YuyvMatchesBt601WithinOneLevel) {
  const int w = 64, h = 8, stride = w * 2 + 16;  // padded rows, as drivers may give
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(stride) * h, 0xEE);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> y(16, 235), c(16, 240);
  for (int r = 0; r < h; ++r)
    for (int x = 0; x < w * 2; x += 4) {
      std::uint8_t* p = yuyv.data() + r * stride + x;
      p[0] = static_cast<std::uint8_t>(y(rng));
      p[1] = static_cast<std::uint8_t>(c(rng));
      p[2] = static_cast<std::uint8_t>(y(rng));
      p[3] = static_cast<std::uint8_t>(c(rng));
    }
  std::vector<std::uint8_t> rgb;
  ASSERT_TRUE(ToRgb24({yuyv, "YUYV", w, h, stride, {}}, rgb).ok());
  ASSERT_EQ(rgb.size(), static_cast<std::size_t>(w * h * 3));
  double worst = 0;
  for (int r = 0; r < h; ++r)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* p = yuyv.data() + r * stride + (x / 2) * 4;
      const auto ref = RefRgb(p[(x % 2) * 2], p[1], p[3]);
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, std::abs(rgb[(r * w + x) * 3 + k] - ref[k]));
    }
  EXPECT_LE(worst, 1.0);
}

// Y'CbCr to R'G'B' straight from the matrix's definition (kr, kb) and the range.
std::array<double, 3> RefRgbAs(double kr, double kb, bool limited, int y, int u, int v) {
  const double kg = 1 - kr - kb;
  const double yy = limited ? (y - 16) * 255.0 / 219.0 : y;
  const double cb = (u - 128.0) * (limited ? 255.0 / 224.0 : 1.0);
  const double cr = (v - 128.0) * (limited ? 255.0 / 224.0 : 1.0);
  auto cl = [](double x) { return std::clamp(x, 0.0, 255.0); };
  return {cl(yy + 2 * (1 - kr) * cr), cl(yy - 2 * kb * (1 - kb) / kg * cb - 2 * kr * (1 - kr) / kg * cr),
          cl(yy + 2 * (1 - kb) * cb)};
}

TEST(PixelConvert, YuyvFollowsTheFormatsMatrixAndRange) {
  struct Case {
    YuvEncoding enc;
    double kr, kb;
  };
  const Case cases[] = {{{YuvMatrix::kBt601, YuvRange::kFull}, 0.299, 0.114},
                        {{YuvMatrix::kBt709, YuvRange::kLimited}, 0.2126, 0.0722},
                        {{YuvMatrix::kBt709, YuvRange::kFull}, 0.2126, 0.0722},
                        {{YuvMatrix::kBt2020, YuvRange::kLimited}, 0.2627, 0.0593}};
  const int w = 32, h = 4;
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(w) * h * 2);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> any(0, 255);
  for (auto& b : yuyv) b = static_cast<std::uint8_t>(any(rng));
  for (const Case& c : cases) {
    NativeImage img{yuyv, "YUYV", w, h, 0, {}};
    img.yuv = c.enc;
    std::vector<std::uint8_t> rgb;
    ASSERT_TRUE(ToRgb24(img, rgb).ok());
    double worst = 0;
    for (int i = 0; i < w * h; ++i) {
      const std::uint8_t* p = yuyv.data() + (i / 2) * 4;
      const auto ref = RefRgbAs(c.kr, c.kb, c.enc.range == YuvRange::kLimited, p[(i % 2) * 2],
                                p[1], p[3]);
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(rgb[i * 3 + k] - ref[k]));
    }
    EXPECT_LE(worst, 1.0) << static_cast<int>(c.enc.matrix) << "/" << static_cast<int>(c.enc.range);
  }
  // Full-range BT.709 red is not BT.601's: Y' 128, Cr +72 gives R' 241 against 229.
  const std::vector<std::uint8_t> px = {128, 128, 128, 200};
  NativeImage img{px, "YUYV", 2, 1, 0, {}};
  img.yuv = {YuvMatrix::kBt709, YuvRange::kFull};
  std::vector<std::uint8_t> rgb;
  ASSERT_TRUE(ToRgb24(img, rgb).ok());
  EXPECT_NEAR(rgb[0], 128 + 1.5748 * 72, 1.0);
  img.yuv = {YuvMatrix::kBt601, YuvRange::kFull};
  ASSERT_TRUE(ToRgb24(img, rgb).ok());
  EXPECT_NEAR(rgb[0], 128 + 1.402 * 72, 1.0);
}

TEST(PixelConvert, YuyvBlackAndWhite) {
  const std::vector<std::uint8_t> yuyv = {16, 128, 235, 128};
  std::vector<std::uint8_t> rgb;
  ASSERT_TRUE(ToRgb24({yuyv, "YUYV", 2, 1, 0, {}}, rgb).ok());
  EXPECT_EQ(rgb, (std::vector<std::uint8_t>{0, 0, 0, 255, 255, 255}));
}

TEST(PixelConvert, Bgr24IsSwappedAndRgb24Copied) {
  const std::vector<std::uint8_t> bgr = {1, 2, 3, 4, 5, 6};
  std::vector<std::uint8_t> rgb;
  ASSERT_TRUE(ToRgb24({bgr, "BGR24", 2, 1, 0, {}}, rgb).ok());
  EXPECT_EQ(rgb, (std::vector<std::uint8_t>{3, 2, 1, 6, 5, 4}));
  ASSERT_TRUE(ToRgb24({bgr, "RGB24", 2, 1, 0, {}}, rgb).ok());
  EXPECT_EQ(rgb, bgr);
}

TEST(PixelConvert, SoftwareGainsScaleAndClamp) {
  const std::vector<std::uint8_t> px = {100, 100, 200};
  std::vector<std::uint8_t> rgb;
  ASSERT_TRUE(ToRgb24({px, "RGB24", 1, 1, 0, {}}, rgb, {1.5, 1.0, 2.0}).ok());
  EXPECT_EQ(rgb, (std::vector<std::uint8_t>{150, 100, 255}));
}

TEST(PixelConvert, RejectsShortBuffersOddYuyvAndUnknownFormats) {
  std::vector<std::uint8_t> small(10), rgb;
  EXPECT_EQ(ToRgb24({small, "RGB24", 4, 4, 0, {}}, rgb).code(), Code::kDataLoss);
  EXPECT_EQ(ToRgb24({small, "YUYV", 3, 1, 0, {}}, rgb).code(), Code::kInvalidArgument);
  EXPECT_EQ(ToRgb24({small, "NV12", 2, 2, 0, {}}, rgb).code(), Code::kUnsupported);
  EXPECT_FALSE(CanConvert("NV12"));
  EXPECT_TRUE(CanConvert("YUYV"));
}

#ifdef ER_TEST_JPEG
std::vector<std::uint8_t> EncodeJpeg(const std::vector<std::uint8_t>& rgb, int w, int h) {
  jpeg_compress_struct c{};
  jpeg_error_mgr err{};
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &buf, &size);
  c.image_width = w;
  c.image_height = h;
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, 95, TRUE);
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row = const_cast<std::uint8_t*>(rgb.data()) + c.next_scanline * w * 3;
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  std::vector<std::uint8_t> out(buf, buf + size);
  jpeg_destroy_compress(&c);
  free(buf);
  return out;
}

TEST(PixelConvert, MjpgDecodesCloseToTheSourceAndRejectsDamage) {
  if (!CanConvert("MJPG")) GTEST_SKIP() << "built without libjpeg";
  const int w = 64, h = 48;
  std::vector<std::uint8_t> src(w * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &src[(y * w + x) * 3];
      p[0] = static_cast<std::uint8_t>(x * 4);
      p[1] = static_cast<std::uint8_t>(y * 5);
      p[2] = static_cast<std::uint8_t>(128 + 60 * std::sin(x * 0.2));
    }
  const std::vector<std::uint8_t> jpg = EncodeJpeg(src, w, h);
  std::vector<std::uint8_t> rgb;
  ASSERT_TRUE(ToRgb24({jpg, "MJPG", w, h, 0, {}}, rgb).ok());
  double err = 0;
  for (std::size_t i = 0; i < src.size(); ++i) err += std::abs(rgb[i] - src[i]);
  EXPECT_LT(err / src.size(), 3.0);
  // A frame of another size, and a truncated one, are errors, not crashes.
  EXPECT_FALSE(ToRgb24({jpg, "MJPG", w * 2, h, 0, {}}, rgb).ok());
  const std::vector<std::uint8_t> cut(jpg.begin(), jpg.begin() + 20);
  EXPECT_FALSE(ToRgb24({cut, "MJPG", w, h, 0, {}}, rgb).ok());
  const std::vector<std::uint8_t> half(jpg.begin(), jpg.begin() + jpg.size() / 2);
  EXPECT_EQ(ToRgb24({half, "MJPG", w, h, 0, {}}, rgb).code(), Code::kDataLoss);
}
#endif

}  // namespace
}  // namespace er::hal
