#pragma once
// Format negotiation for V4L2, without a device: which of the formats a device offers to ask
// for, given the configured one and what the backend can convert to RGB24.
#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "hal/drivers/pixel_convert.h"

namespace er::hal::v4l2 {

// "YUYV" <-> V4L2_PIX_FMT_YUYV; the config's names for the formats the backend knows
// ("RGB24", "BGR24", "YUYV", "MJPG"); any other fourcc prints as its four characters.
std::uint32_t FourccOf(const std::string& name);  // 0 when the name is not known
std::string FormatName(std::uint32_t fourcc);

// The configured format when the device offers it; else the first convertible format the
// device offers, in ConvertibleFormats() order. kUnsupported names $.camera.pixel_format and
// lists what the device offers.
Status ChooseFormat(const std::string& configured, const std::vector<std::uint32_t>& offered,
                    std::uint32_t& chosen);

// What S_FMT gave back must be the configured size; the message names width/height.
Status CheckNegotiatedSize(int want_w, int want_h, int got_w, int got_h,
                           const std::string& sizes_offered);

// The YUV encoding of a format from v4l2_pix_format's colorspace, ycbcr_enc and quantization,
// with the kernel's defaults where a field is DEFAULT (V4L2_MAP_YCBCR_ENC_DEFAULT,
// V4L2_MAP_QUANTIZATION_DEFAULT): BT.601 limited for most webcams, full range for the JPEG
// colorspace, BT.709 for REC709. Encodings the converter lacks (XV601, SMPTE240M) map to the
// nearest matrix.
YuvEncoding YuvEncodingOf(std::uint32_t colorspace, std::uint32_t ycbcr_enc,
                          std::uint32_t quantization);

}  // namespace er::hal::v4l2
