#include "hal/v4l2/v4l2_format.h"

#include <linux/videodev2.h>

#include <algorithm>

#include "hal/drivers/pixel_convert.h"

namespace er::hal::v4l2 {
namespace {

struct Known {
  const char* name;
  std::uint32_t fourcc;
};
constexpr Known kKnown[] = {{"RGB24", V4L2_PIX_FMT_RGB24},
                            {"BGR24", V4L2_PIX_FMT_BGR24},
                            {"YUYV", V4L2_PIX_FMT_YUYV},
                            {"MJPG", V4L2_PIX_FMT_MJPEG}};

bool Offers(const std::vector<std::uint32_t>& offered, std::uint32_t f) {
  return std::find(offered.begin(), offered.end(), f) != offered.end();
}

}  // namespace

std::uint32_t FourccOf(const std::string& name) {
  for (const Known& k : kKnown)
    if (name == k.name) return k.fourcc;
  return 0;
}

std::string FormatName(std::uint32_t fourcc) {
  for (const Known& k : kKnown)
    if (fourcc == k.fourcc) return k.name;
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    s[i] = (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

Status ChooseFormat(const std::string& configured, const std::vector<std::uint32_t>& offered,
                    std::uint32_t& chosen) {
  const std::uint32_t want = FourccOf(configured);
  if (want != 0 && CanConvert(configured) && Offers(offered, want)) {
    chosen = want;
    return Status::Ok();
  }
  for (const std::string& name : ConvertibleFormats()) {
    if (Offers(offered, FourccOf(name))) {
      chosen = FourccOf(name);
      return Status::Ok();
    }
  }
  std::string have;
  for (std::uint32_t f : offered) have += (have.empty() ? "" : ", ") + FormatName(f);
  std::string can;
  for (const std::string& f : ConvertibleFormats()) can += (can.empty() ? "" : ", ") + f;
  return {Code::kUnsupported, "pixel_format: the device offers " +
                                  (have.empty() ? std::string("no capture format") : have) +
                                  "; neither " + configured + " nor a format this build converts (" +
                                  can + ")"};
}

Status CheckNegotiatedSize(int want_w, int want_h, int got_w, int got_h,
                           const std::string& sizes_offered) {
  if (want_w == got_w && want_h == got_h) return Status::Ok();
  return {Code::kUnsupported,
          "width, height: " + std::to_string(want_w) + "x" + std::to_string(want_h) +
              " asked, the device gives " + std::to_string(got_w) + "x" + std::to_string(got_h) +
              (sizes_offered.empty() ? std::string() : " (sizes offered: " + sizes_offered + ")")};
}

YuvEncoding YuvEncodingOf(std::uint32_t colorspace, std::uint32_t ycbcr_enc,
                          std::uint32_t quantization) {
  if (ycbcr_enc == V4L2_YCBCR_ENC_DEFAULT) ycbcr_enc = V4L2_MAP_YCBCR_ENC_DEFAULT(colorspace);
  if (quantization == V4L2_QUANTIZATION_DEFAULT)
    quantization = V4L2_MAP_QUANTIZATION_DEFAULT(false, colorspace, ycbcr_enc);
  YuvEncoding e;
  switch (ycbcr_enc) {
    case V4L2_YCBCR_ENC_709:
    case V4L2_YCBCR_ENC_XV709:
    case V4L2_YCBCR_ENC_SMPTE240M: e.matrix = YuvMatrix::kBt709; break;
    case V4L2_YCBCR_ENC_BT2020:
    case V4L2_YCBCR_ENC_BT2020_CONST_LUM: e.matrix = YuvMatrix::kBt2020; break;
    default: e.matrix = YuvMatrix::kBt601; break;
  }
  e.range = quantization == V4L2_QUANTIZATION_FULL_RANGE ? YuvRange::kFull : YuvRange::kLimited;
  return e;
}

}  // namespace er::hal::v4l2
