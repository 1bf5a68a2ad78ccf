#include "hal/drivers/pixel_convert.h"

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>

#ifdef ER_HAVE_JPEG
#include <jpeglib.h>
#include <jerror.h>
#endif

namespace er::hal {
namespace {

std::uint8_t Clamp8(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); }

// Y'CbCr to R'G'B' in 8.8 fixed point for one encoding: R = y + rv*v, G = y - gu*u - gv*v,
// B = y + bu*u, with y and the chroma rescaled from the limited range when it is one.
struct YuvCoefficients {
  int y_offset, y_scale, rv, gu, gv, bu;
};

YuvCoefficients CoefficientsFor(const YuvEncoding& e) {
  double kr = 0.299, kb = 0.114;  // BT.601
  if (e.matrix == YuvMatrix::kBt709) kr = 0.2126, kb = 0.0722;
  if (e.matrix == YuvMatrix::kBt2020) kr = 0.2627, kb = 0.0593;
  const double kg = 1 - kr - kb;
  const bool limited = e.range == YuvRange::kLimited;
  const double ys = limited ? 255.0 / 219.0 : 1.0;
  const double cs = limited ? 255.0 / 224.0 : 1.0;
  auto fx = [](double v) { return static_cast<int>(std::lround(v * 256)); };
  return {limited ? 16 : 0,
          fx(ys),
          fx(2 * (1 - kr) * cs),
          fx(2 * kb * (1 - kb) / kg * cs),
          fx(2 * kr * (1 - kr) / kg * cs),
          fx(2 * (1 - kb) * cs)};
}

void YuvToRgb(const YuvCoefficients& k, int y, int u, int v, std::uint8_t* rgb) {
  const int c = k.y_scale * (y - k.y_offset);
  const int d = u - 128;
  const int e = v - 128;
  rgb[0] = Clamp8((c + k.rv * e + 128) >> 8);
  rgb[1] = Clamp8((c - k.gu * d - k.gv * e + 128) >> 8);
  rgb[2] = Clamp8((c + k.bu * d + 128) >> 8);
}

Status CheckSize(const NativeImage& in, int bpp, std::size_t& stride) {
  stride = in.stride > 0 ? static_cast<std::size_t>(in.stride)
                         : static_cast<std::size_t>(in.width) * bpp;
  if (stride < static_cast<std::size_t>(in.width) * bpp)
    return {Code::kInvalidArgument, in.format + ": stride " + std::to_string(stride) +
                                        " is shorter than a row"};
  const std::size_t need =
      stride * static_cast<std::size_t>(in.height - 1) + static_cast<std::size_t>(in.width) * bpp;
  if (in.bytes.size() < need)
    return {Code::kDataLoss, in.format + ": " + std::to_string(in.bytes.size()) + " bytes for a " +
                                 std::to_string(in.width) + "x" + std::to_string(in.height) +
                                 " frame (needs " + std::to_string(need) + ")"};
  return Status::Ok();
}

#ifdef ER_HAVE_JPEG
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
  bool truncated;
};

// Warnings are mostly harmless on webcam MJPG (extraneous bytes); a premature end of data is
// not: libjpeg would fill the rest of the frame with grey.
void OnJpegMessage(j_common_ptr cinfo, int level) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  if (level < 0 && cinfo->err->msg_code == JWRN_JPEG_EOF) err->truncated = true;
}

void OnJpegError(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

// libjpeg(-turbo) rather than a hand-written decoder: MJPG webcams emit baseline JPEG without
// Huffman tables, which libjpeg-turbo fills in with the standard ones.
Status DecodeMjpg(const NativeImage& in, std::vector<std::uint8_t>& out) {
  jpeg_decompress_struct cinfo{};
  JpegError err{};
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = OnJpegError;
  err.mgr.emit_message = OnJpegMessage;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return {Code::kDataLoss, std::string("MJPG: ") + err.message};
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, in.bytes.data(), static_cast<unsigned long>(in.bytes.size()));
  if (jpeg_read_header(&cinfo, TRUE) != JPEG_HEADER_OK) {
    jpeg_destroy_decompress(&cinfo);
    return {Code::kDataLoss, "MJPG: no JPEG header"};
  }
  cinfo.out_color_space = JCS_RGB;
  jpeg_start_decompress(&cinfo);
  if (static_cast<int>(cinfo.output_width) != in.width ||
      static_cast<int>(cinfo.output_height) != in.height || cinfo.output_components != 3) {
    const std::string got = std::to_string(cinfo.output_width) + "x" +
                            std::to_string(cinfo.output_height);
    jpeg_destroy_decompress(&cinfo);
    return {Code::kDataLoss, "MJPG: the frame is " + got + ", the stream " +
                                 std::to_string(in.width) + "x" + std::to_string(in.height)};
  }
  const std::size_t row = static_cast<std::size_t>(in.width) * 3;
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW p = out.data() + row * cinfo.output_scanline;
    jpeg_read_scanlines(&cinfo, &p, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  if (err.truncated) return {Code::kDataLoss, "MJPG: the frame's data ends early"};
  return Status::Ok();
}
#endif

void ApplyGains(std::vector<std::uint8_t>& rgb, const std::array<double, 3>& gains) {
  if (gains[0] == 1 && gains[1] == 1 && gains[2] == 1) return;
  std::array<std::array<std::uint8_t, 256>, 3> lut;
  for (int c = 0; c < 3; ++c)
    for (int v = 0; v < 256; ++v) lut[c][v] = Clamp8(static_cast<int>(std::lround(v * gains[c])));
  for (std::size_t i = 0; i + 2 < rgb.size(); i += 3)
    for (int c = 0; c < 3; ++c) rgb[i + c] = lut[c][rgb[i + c]];
}

}  // namespace

const std::vector<std::string>& ConvertibleFormats() {
#ifdef ER_HAVE_JPEG
  static const std::vector<std::string> formats = {"RGB24", "BGR24", "YUYV", "MJPG"};
#else
  static const std::vector<std::string> formats = {"RGB24", "BGR24", "YUYV"};
#endif
  return formats;
}

bool CanConvert(const std::string& format) {
  const auto& f = ConvertibleFormats();
  return std::find(f.begin(), f.end(), format) != f.end();
}

Status ToRgb24(const NativeImage& in, std::vector<std::uint8_t>& out,
               const std::array<double, 3>& gains) {
  if (in.width <= 0 || in.height <= 0)
    return {Code::kInvalidArgument, "frame size " + std::to_string(in.width) + "x" +
                                        std::to_string(in.height)};
  if (!CanConvert(in.format))
    return {Code::kUnsupported, "no conversion from " + in.format + " to RGB24 in this build"};
  const std::size_t w = static_cast<std::size_t>(in.width);
  const std::size_t h = static_cast<std::size_t>(in.height);
  out.resize(w * h * 3);
  std::size_t stride = 0;
  if (in.format == "RGB24" || in.format == "BGR24") {
    ER_RETURN_IF_ERROR(CheckSize(in, 3, stride));
    const bool swap = in.format == "BGR24";
    for (std::size_t y = 0; y < h; ++y) {
      const std::uint8_t* src = in.bytes.data() + y * stride;
      std::uint8_t* dst = out.data() + y * w * 3;
      if (!swap) {
        std::copy(src, src + w * 3, dst);
        continue;
      }
      for (std::size_t x = 0; x < w; ++x) {
        dst[3 * x] = src[3 * x + 2];
        dst[3 * x + 1] = src[3 * x + 1];
        dst[3 * x + 2] = src[3 * x];
      }
    }
  } else if (in.format == "YUYV") {
    if (in.width % 2 != 0) return {Code::kInvalidArgument, "YUYV: odd width " + std::to_string(w)};
    ER_RETURN_IF_ERROR(CheckSize(in, 2, stride));
    const YuvCoefficients k = CoefficientsFor(in.yuv);
    for (std::size_t y = 0; y < h; ++y) {
      const std::uint8_t* src = in.bytes.data() + y * stride;
      std::uint8_t* dst = out.data() + y * w * 3;
      for (std::size_t x = 0; x < w; x += 2, src += 4, dst += 6) {
        YuvToRgb(k, src[0], src[1], src[3], dst);
        YuvToRgb(k, src[2], src[1], src[3], dst + 3);
      }
    }
  } else {
#ifdef ER_HAVE_JPEG
    ER_RETURN_IF_ERROR(DecodeMjpg(in, out));
#endif
  }
  ApplyGains(out, gains);
  return Status::Ok();
}

}  // namespace er::hal
