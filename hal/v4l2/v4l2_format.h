#pragma once
// Format negotiation for V4L2, without a device: which of the formats a device offers to ask
// for, given the configured one and what the backend can convert to RGB24.
#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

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

}  // namespace er::hal::v4l2
