// PNG through OpenCV: lossless RGB order both ways, RGBA, and clear read errors.
#include <gtest/gtest.h>

#include <fstream>

#include "common/image_io.h"
#include "tests/dataset/synthetic_capture.h"

namespace er {
namespace {
using testing::TempDir;

// Made with Python's zlib, independently of OpenCV: 2x1 RGB (red, blue) and 1x1 RGBA.
const unsigned char kRedBlue[] = {0x89,0x50,0x4e,0x47,0x0d,0x0a,0x1a,0x0a,0x00,0x00,0x00,0x0d,0x49,0x48,0x44,0x52,0x00,0x00,0x00,0x02,0x00,0x00,0x00,0x01,0x08,0x02,0x00,0x00,0x00,0x7b,0x40,0xe8,0xdd,0x00,0x00,0x00,0x0d,0x49,0x44,0x41,0x54,0x78,0x9c,0x63,0xf8,0xcf,0x00,0x04,0xff,0x01,0x07,0x00,0x01,0xff,0xe2,0x23,0x9e,0x59,0x00,0x00,0x00,0x00,0x49,0x45,0x4e,0x44,0xae,0x42,0x60,0x82};
const unsigned char kRgba[] = {0x89,0x50,0x4e,0x47,0x0d,0x0a,0x1a,0x0a,0x00,0x00,0x00,0x0d,0x49,0x48,0x44,0x52,0x00,0x00,0x00,0x01,0x00,0x00,0x00,0x01,0x08,0x06,0x00,0x00,0x00,0x1f,0x15,0xc4,0x89,0x00,0x00,0x00,0x0d,0x49,0x44,0x41,0x54,0x78,0x9c,0x63,0xe0,0x12,0x91,0xd3,0x00,0x00,0x00,0xcd,0x00,0x65,0x6a,0x99,0x84,0x42,0x00,0x00,0x00,0x00,0x49,0x45,0x4e,0x44,0xae,0x42,0x60,0x82};

std::string Put(const TempDir& tmp, const char* name, const unsigned char* p, std::size_t n) {
  const std::string path = tmp.path() + "/" + name;
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(p), n);
  return path;
}

// IHDR colour type: 2 = RGB, 6 = RGBA.
int ColourType(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char head[26] = {};
  in.read(head, sizeof head);
  return head[25];
}

RgbImage Gradient(int w, int h) {
  RgbImage img;
  img.width = w;
  img.height = h;
  img.data.resize(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      img.At(x, y)[0] = static_cast<std::uint8_t>(x * 7);
      img.At(x, y)[1] = static_cast<std::uint8_t>(y * 11);
      img.At(x, y)[2] = static_cast<std::uint8_t>(x * y);
    }
  return img;
}

TEST(ImageIo, PngRoundTripIsLossless) {
  TempDir tmp;
  const RgbImage img = Gradient(17, 9);
  const std::string path = tmp.path() + "/a.png";
  ASSERT_TRUE(WritePng(path, img).ok());
  RgbImage back;
  ASSERT_TRUE(ReadPng(path, back).ok());
  EXPECT_EQ(back.width, 17);
  EXPECT_EQ(back.height, 9);
  EXPECT_EQ(back.data, img.data);
  EXPECT_EQ(ColourType(path), 2);
  EXPECT_FALSE(EncodePng(img).empty());
}

TEST(ImageIo, ReadsStandardPngInRgbOrder) {
  TempDir tmp;
  RgbImage img;
  ASSERT_TRUE(ReadPng(Put(tmp, "rb.png", kRedBlue, sizeof kRedBlue), img).ok());
  ASSERT_EQ(img.width, 2);
  EXPECT_EQ(img.data, (std::vector<std::uint8_t>{255, 0, 0, 0, 0, 255}));
  ASSERT_TRUE(ReadPng(Put(tmp, "rgba.png", kRgba, sizeof kRgba), img).ok());
  EXPECT_EQ(img.data, (std::vector<std::uint8_t>{10, 20, 30}));
  // ReadPng reads standard files right, so WritePng -> ReadPng equality means WritePng writes
  // standard RGB too.
}

TEST(ImageIo, RgbaKeepsAlpha) {
  TempDir tmp;
  const RgbImage img = Gradient(6, 4);
  std::vector<std::uint8_t> alpha(24);
  for (std::size_t i = 0; i < alpha.size(); ++i) alpha[i] = static_cast<std::uint8_t>(i * 10);
  const std::string path = tmp.path() + "/rgba.png";
  ASSERT_TRUE(WritePngRgba(path, img, alpha).ok());
  EXPECT_EQ(ColourType(path), 6);
  RgbImage back;
  ASSERT_TRUE(ReadPng(path, back).ok());
  EXPECT_EQ(back.data, img.data);
  EXPECT_EQ(WritePngRgba(path, img, std::span<const std::uint8_t>(alpha).first(5)).code(),
            Code::kInvalidArgument);
}

TEST(ImageIo, BadInputsAreErrors) {
  TempDir tmp;
  RgbImage img = Gradient(4, 4);
  img.data.pop_back();
  EXPECT_EQ(WritePng(tmp.path() + "/x.png", img).code(), Code::kInvalidArgument);
  RgbImage out;
  EXPECT_EQ(ReadPng(tmp.path() + "/absent.png", out).code(), Code::kNotFound);
  std::ofstream(tmp.path() + "/junk.png") << "not a png";
  const Status s = ReadPng(tmp.path() + "/junk.png", out);
  EXPECT_EQ(s.code(), Code::kDataLoss);
  EXPECT_NE(s.message().find("junk.png"), std::string::npos);
}

}  // namespace
}  // namespace er
