#include "host/receive/receiver_options.h"

#include <charconv>

namespace er {

Status ParseHostPort(const std::string& text, std::string& host, std::uint16_t& port) {
  const Status bad(Code::kInvalidArgument,
                   "listen address \"" + text + "\": expected HOST:PORT, e.g. 0.0.0.0:7700");
  std::string h;
  std::string p;
  if (!text.empty() && text[0] == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':')
      return bad;
    h = text.substr(1, close - 1);
    p = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos) return bad;
    h = text.substr(0, colon);
    p = text.substr(colon + 1);
    if (h.find(':') != std::string::npos) return bad;  // bare IPv6 needs brackets
  }
  if (h.empty() || p.empty()) return bad;
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), value);
  if (ec != std::errc() || end != p.data() + p.size() || value > 65535)
    return {Code::kInvalidArgument,
            "listen address \"" + text + "\": port must be a number from 0 to 65535"};
  host = h;
  port = static_cast<std::uint16_t>(value);
  return Status::Ok();
}

Status ReceiverOptions::Check() const {
  std::string host;
  std::uint16_t port = 0;
  ER_RETURN_IF_ERROR(ParseHostPort(listen, host, port));
  if (out_dir.empty()) return {Code::kInvalidArgument, "out_dir: must not be empty"};
  if (!(idle_timeout_s >= 0))
    return {Code::kInvalidArgument, "idle_timeout_s: expected a number >= 0"};
  if (progress_every < 1) return {Code::kInvalidArgument, "progress_every: expected >= 1"};
  return writer.Check().Prefixed("writer");
}

}  // namespace er
