#pragma once
// The rig-to-host wire format. Every message is
//   fixed header (32 bytes, little-endian) | JSON tag (tag_len bytes) | payload (payload_len bytes)
// header: magic "ERW1" (u32) | version (u16) | type (u16) | header_len (u32, = 32) |
//         tag_len (u32) | payload_len (u64) | crc32c (u32) | reserved (u32, 0)
// The CRC32C covers the header with its crc field set to zero, then the tag, then the payload.
// The same bytes are what the rig keeps in its spool, so a spooled file is checked the same way.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace er {

constexpr std::uint32_t kWireMagic = 0x31575245u;  // "ERW1" read as little-endian u32
constexpr std::uint16_t kWireVersion = 1;
constexpr std::size_t kWireHeaderSize = 32;

enum class MessageType : std::uint16_t {
  kFrame = 1,         // tag: FrameTag; payload: pixels or a range-scan PLY
  kAck = 2,           // host -> rig; tag: {"session_id", "seq"}; no payload
  kSessionStart = 3,  // tag: {"session_id", "seq", "profile", ...}; payload: rig-config JSON
  kSessionEnd = 4,    // tag: {"session_id", "seq", "status", "frames"}; no payload
  kAttachment = 5,    // tag: {"session_id", "seq", "name"}; payload: a file (ground truth, logs)
};
const char* MessageTypeName(MessageType t);

struct WireLimits {
  std::uint32_t max_tag_bytes = 1u << 20;           // 1 MiB of JSON is far more than any tag
  std::uint64_t max_payload_bytes = 1ull << 30;     // 1 GiB: a 12-bit 8K frame fits
};

// What a decoder can reject, each with its own code so callers and tests can tell them apart.
enum class WireError {
  kNone,
  kTruncated,
  kBadMagic,
  kBadVersion,
  kBadHeaderLength,
  kBadType,
  kTagTooLong,
  kPayloadTooLong,
  kCrcMismatch,
  kBadTag,  // not JSON, not an object, or missing session_id / seq
  kTrailingBytes,
};
const char* WireErrorName(WireError e);

struct WireHeader {
  std::uint32_t magic = kWireMagic;
  std::uint16_t version = kWireVersion;
  MessageType type = MessageType::kFrame;
  std::uint32_t header_len = kWireHeaderSize;
  std::uint32_t tag_len = 0;
  std::uint64_t payload_len = 0;
  std::uint32_t crc32c = 0;
};

struct Message {
  MessageType type = MessageType::kFrame;
  nlohmann::json tag;
  std::vector<std::uint8_t> payload;

  std::string session_id() const;
  std::uint64_t seq() const;
};

// Header plus tag bytes, CRC filled in over header, tag and payload. Send the payload after it
// (it is not copied, so a frame's pixels go to the socket or spool straight from the camera).
std::vector<std::uint8_t> EncodePrefix(MessageType type, const std::string& tag_json,
                                       std::span<const std::uint8_t> payload);
// The whole message in one buffer, for small messages and tests.
std::vector<std::uint8_t> Encode(const Message& m);

// Reads and checks the 32 header bytes: magic, version, header length, type and both lengths
// against the limits. Nothing is allocated from a length before this has passed.
WireError ParseHeader(std::span<const std::uint8_t> bytes, const WireLimits& limits,
                      WireHeader& out);
// Checks the CRC and parses the tag of a message whose header passed ParseHeader.
WireError FinishMessage(const WireHeader& h, std::span<const std::uint8_t> tag,
                        std::span<const std::uint8_t> payload, Message& out);
// Decodes exactly one message that fills `bytes`; bytes left over are kTrailingBytes, so a spool
// file holds one message only.
WireError Decode(std::span<const std::uint8_t> bytes, const WireLimits& limits, Message& out);

// A Status for a decoder result, naming what was wrong and where ("spool/000042.msg: ...").
Status WireStatus(WireError e, const std::string& where);

}  // namespace er
