#include "common/image_io.h"

#include <cstring>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/atomic_file.h"

namespace er {
namespace {

// zlib level 1: the receiver encodes every colour frame while the rig streams, and level 1 is
// several times faster than 6-9 for a file only 10-20 % larger; PNG stays lossless at any level.
constexpr int kPngCompression = 1;

Status Encode(const cv::Mat& bgr_or_bgra, std::vector<std::uint8_t>& out) {
  const std::vector<int> params{cv::IMWRITE_PNG_COMPRESSION, kPngCompression};
  try {
    if (!cv::imencode(".png", bgr_or_bgra, out, params))
      return {Code::kIo, "PNG encoder failed"};
  } catch (const cv::Exception& e) {
    return {Code::kIo, std::string("PNG encoder failed: ") + e.what()};
  }
  return Status::Ok();
}

cv::Mat Bgr(const RgbImage& img) {
  // The Mat only views img.data (const_cast: cvtColor reads it, never writes).
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

Status CheckImage(const RgbImage& img) {
  if (img.width <= 0 || img.height <= 0)
    return {Code::kInvalidArgument, "image has no pixels (" + std::to_string(img.width) + "x" +
                                        std::to_string(img.height) + ")"};
  if (img.data.size() != static_cast<std::size_t>(img.width) * img.height * 3)
    return {Code::kInvalidArgument, "image data holds " + std::to_string(img.data.size()) +
                                        " bytes, expected width*height*3"};
  return Status::Ok();
}

}  // namespace

std::vector<std::uint8_t> EncodePng(const RgbImage& img) {
  std::vector<std::uint8_t> out;
  if (!CheckImage(img).ok() || !Encode(Bgr(img), out).ok()) return {};
  return out;
}

Status WritePng(const std::string& path, const RgbImage& img) {
  ER_RETURN_IF_ERROR(CheckImage(img).Prefixed(path));
  std::vector<std::uint8_t> bytes;
  ER_RETURN_IF_ERROR(Encode(Bgr(img), bytes).Prefixed(path));
  return WriteFileAtomic(path, bytes);
}

Status WritePngRgba(const std::string& path, const RgbImage& img,
                    std::span<const std::uint8_t> alpha) {
  ER_RETURN_IF_ERROR(CheckImage(img).Prefixed(path));
  if (alpha.size() != static_cast<std::size_t>(img.width) * img.height)
    return {Code::kInvalidArgument, path + ": alpha holds " + std::to_string(alpha.size()) +
                                        " values, expected width*height"};
  cv::Mat bgr = Bgr(img);
  cv::Mat a(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(alpha.data()));
  cv::Mat bgra;
  cv::merge(std::vector<cv::Mat>{bgr, a}, bgra);  // B, G, R channels then alpha
  std::vector<std::uint8_t> bytes;
  ER_RETURN_IF_ERROR(Encode(bgra, bytes).Prefixed(path));
  return WriteFileAtomic(path, bytes);
}

Status ReadPng(const std::string& path, RgbImage& out) {
  std::string bytes;
  ER_RETURN_IF_ERROR(ReadFile(path, bytes));
  cv::Mat m;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data());
    m = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return {Code::kDataLoss, path + ": not a readable image: " + e.what()};
  }
  if (m.empty()) return {Code::kDataLoss, path + ": not a readable PNG (decoder failed)"};
  if (m.depth() != CV_8U)
    return {Code::kUnsupported, path + ": expected 8 bits per channel"};
  cv::Mat rgb;
  switch (m.channels()) {
    case 1: cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGB); break;
    default:
      return {Code::kUnsupported, path + ": " + std::to_string(m.channels()) + " channels"};
  }
  RgbImage img;
  img.width = rgb.cols;
  img.height = rgb.rows;
  img.data.resize(static_cast<std::size_t>(img.width) * img.height * 3);
  for (int y = 0; y < img.height; ++y)
    std::memcpy(img.At(0, y), rgb.ptr<std::uint8_t>(y), static_cast<std::size_t>(img.width) * 3);
  out = std::move(img);
  return Status::Ok();
}

}  // namespace er
