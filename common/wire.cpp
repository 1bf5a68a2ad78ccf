#include "common/wire.h"

#include <cstring>

#include "common/crc32c.h"

namespace er {
namespace {

void Put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = v & 0xFF;
  p[1] = v >> 8;
}
void Put32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (v >> (8 * i)) & 0xFF;
}
void Put64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = (v >> (8 * i)) & 0xFF;
}
std::uint16_t Get16(const std::uint8_t* p) { return p[0] | (p[1] << 8); }
std::uint32_t Get32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint64_t Get64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

constexpr std::size_t kCrcOffset = 24;

void WriteHeader(const WireHeader& h, std::uint8_t* p) {
  Put32(p + 0, h.magic);
  Put16(p + 4, h.version);
  Put16(p + 6, static_cast<std::uint16_t>(h.type));
  Put32(p + 8, h.header_len);
  Put32(p + 12, h.tag_len);
  Put64(p + 16, h.payload_len);
  Put32(p + 24, h.crc32c);
  Put32(p + 28, 0);
}

std::uint32_t MessageCrc(const std::uint8_t* header, std::span<const std::uint8_t> tag,
                         std::span<const std::uint8_t> payload) {
  std::uint8_t h[kWireHeaderSize];
  std::memcpy(h, header, kWireHeaderSize);
  std::memset(h + kCrcOffset, 0, 4);
  std::uint32_t crc = Crc32c(0, h, kWireHeaderSize);
  crc = Crc32c(crc, tag.data(), tag.size());
  return Crc32c(crc, payload.data(), payload.size());
}

bool KnownType(std::uint16_t t) { return t >= 1 && t <= 5; }

}  // namespace

const char* MessageTypeName(MessageType t) {
  switch (t) {
    case MessageType::kFrame: return "frame";
    case MessageType::kAck: return "ack";
    case MessageType::kSessionStart: return "session-start";
    case MessageType::kSessionEnd: return "session-end";
    case MessageType::kAttachment: return "attachment";
  }
  return "unknown";
}

const char* WireErrorName(WireError e) {
  switch (e) {
    case WireError::kNone: return "no error";
    case WireError::kTruncated: return "truncated message";
    case WireError::kBadMagic: return "bad magic (not an EigenRig message)";
    case WireError::kBadVersion: return "unknown wire version";
    case WireError::kBadHeaderLength: return "bad header length";
    case WireError::kBadType: return "unknown message type";
    case WireError::kTagTooLong: return "tag length over the limit";
    case WireError::kPayloadTooLong: return "payload length over the limit";
    case WireError::kCrcMismatch: return "CRC32C mismatch";
    case WireError::kBadTag: return "bad JSON tag";
    case WireError::kTrailingBytes: return "bytes after the end of the message";
  }
  return "?";
}

std::string Message::session_id() const {
  auto it = tag.find("session_id");
  return it != tag.end() && it->is_string() ? it->get<std::string>() : std::string();
}

std::uint64_t Message::seq() const {
  auto it = tag.find("seq");
  return it != tag.end() && it->is_number_unsigned() ? it->get<std::uint64_t>() : 0;
}

std::vector<std::uint8_t> EncodePrefix(MessageType type, const std::string& tag_json,
                                       std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> out(kWireHeaderSize + tag_json.size());
  WireHeader h;
  h.type = type;
  h.tag_len = static_cast<std::uint32_t>(tag_json.size());
  h.payload_len = payload.size();
  WriteHeader(h, out.data());
  std::memcpy(out.data() + kWireHeaderSize, tag_json.data(), tag_json.size());
  const std::uint32_t crc = MessageCrc(
      out.data(), {out.data() + kWireHeaderSize, tag_json.size()}, payload);
  Put32(out.data() + kCrcOffset, crc);
  return out;
}

std::vector<std::uint8_t> Encode(const Message& m) {
  std::vector<std::uint8_t> out = EncodePrefix(m.type, m.tag.dump(), m.payload);
  out.insert(out.end(), m.payload.begin(), m.payload.end());
  return out;
}

WireError ParseHeader(std::span<const std::uint8_t> bytes, const WireLimits& limits,
                      WireHeader& out) {
  if (bytes.size() < kWireHeaderSize) return WireError::kTruncated;
  const std::uint8_t* p = bytes.data();
  WireHeader h;
  h.magic = Get32(p);
  if (h.magic != kWireMagic) return WireError::kBadMagic;
  h.version = Get16(p + 4);
  if (h.version != kWireVersion) return WireError::kBadVersion;
  const std::uint16_t type = Get16(p + 6);
  h.header_len = Get32(p + 8);
  if (h.header_len != kWireHeaderSize) return WireError::kBadHeaderLength;
  if (!KnownType(type)) return WireError::kBadType;
  h.type = static_cast<MessageType>(type);
  h.tag_len = Get32(p + 12);
  if (h.tag_len > limits.max_tag_bytes) return WireError::kTagTooLong;
  h.payload_len = Get64(p + 16);
  if (h.payload_len > limits.max_payload_bytes) return WireError::kPayloadTooLong;
  h.crc32c = Get32(p + kCrcOffset);
  out = h;
  return WireError::kNone;
}

WireError FinishMessage(const WireHeader& h, std::span<const std::uint8_t> tag,
                        std::span<const std::uint8_t> payload, Message& out) {
  if (tag.size() != h.tag_len || payload.size() != h.payload_len) return WireError::kTruncated;
  std::uint8_t header[kWireHeaderSize];
  WriteHeader(h, header);
  if (MessageCrc(header, tag, payload) != h.crc32c) return WireError::kCrcMismatch;
  nlohmann::json j = nlohmann::json::parse(tag.begin(), tag.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return WireError::kBadTag;
  auto sid = j.find("session_id");
  auto seq = j.find("seq");
  if (sid == j.end() || !sid->is_string() || seq == j.end() || !seq->is_number_unsigned())
    return WireError::kBadTag;
  out.type = h.type;
  out.tag = std::move(j);
  out.payload.assign(payload.begin(), payload.end());
  return WireError::kNone;
}

WireError Decode(std::span<const std::uint8_t> bytes, const WireLimits& limits, Message& out) {
  WireHeader h;
  WireError e = ParseHeader(bytes, limits, h);
  if (e != WireError::kNone) return e;
  const std::uint64_t body = static_cast<std::uint64_t>(h.tag_len) + h.payload_len;
  const std::uint64_t have = bytes.size() - kWireHeaderSize;
  if (have < body) return WireError::kTruncated;
  if (have > body) return WireError::kTrailingBytes;
  const auto tag = bytes.subspan(kWireHeaderSize, h.tag_len);
  const auto payload = bytes.subspan(kWireHeaderSize + h.tag_len, h.payload_len);
  return FinishMessage(h, tag, payload, out);
}

Status WireStatus(WireError e, const std::string& where) {
  if (e == WireError::kNone) return Status::Ok();
  return {Code::kDataLoss, where + ": " + WireErrorName(e)};
}

}  // namespace er
