#include "common/wire.h"

#include <gtest/gtest.h>

#include "common/crc32c.h"
#include "common/frame_tag.h"

namespace er {
namespace {

Message SampleFrame() {
  FrameTag tag;
  tag.session_id = "20261213T120000Z-abcd";
  tag.seq = 7;
  tag.pass = Pass::kColour;
  tag.light_id = 1;
  tag.step_index = 3;
  tag.commanded_angle_deg = 9.0;
  tag.measured_angle_deg = 9.01;
  tag.capture_ns = 123456789;
  tag.settled_ns = 123000000;
  tag.exposure_us = 8000;
  tag.device = "sim-camera";
  tag.pixel_format = "RGB24";
  tag.width = 4;
  tag.height = 2;
  Message m;
  m.type = MessageType::kFrame;
  for (int i = 0; i < 4 * 2 * 3; ++i) m.payload.push_back(static_cast<std::uint8_t>(i * 7));
  tag.payload_crc32c = Crc32c(0, m.payload.data(), m.payload.size());
  m.tag = tag.ToJson();
  return m;
}

TEST(Crc32c, KnownVector) {
  // The standard check value of CRC-32C for "123456789".
  const char* s = "123456789";
  EXPECT_EQ(Crc32c(0, s, 9), 0xE3069283u);
  // Incremental equals one-shot, including odd lengths that exercise the byte tail.
  EXPECT_EQ(Crc32c(Crc32c(0, s, 4), s + 4, 5), 0xE3069283u);
  std::vector<std::uint8_t> big(100003);
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<std::uint8_t>(i * 31 + 7);
  const std::uint32_t whole = Crc32c(0, big.data(), big.size());
  EXPECT_EQ(Crc32c(Crc32c(0, big.data(), 50001), big.data() + 50001, big.size() - 50001), whole);
}

TEST(Wire, RoundTrip) {
  const Message m = SampleFrame();
  const auto bytes = Encode(m);
  ASSERT_EQ(bytes.size(), kWireHeaderSize + m.tag.dump().size() + m.payload.size());
  Message out;
  ASSERT_EQ(Decode(bytes, WireLimits{}, out), WireError::kNone);
  EXPECT_EQ(out.type, MessageType::kFrame);
  EXPECT_EQ(out.payload, m.payload);
  EXPECT_EQ(out.tag, m.tag);
  EXPECT_EQ(out.seq(), 7u);
  EXPECT_EQ(out.session_id(), "20261213T120000Z-abcd");
  FrameTag tag;
  ASSERT_TRUE(FrameTag::FromJson(out.tag, tag).ok());
  EXPECT_EQ(tag.light_id, 1);
  EXPECT_EQ(tag.pass, Pass::kColour);
  EXPECT_DOUBLE_EQ(tag.measured_angle_deg, 9.01);
}

TEST(Wire, PrefixPlusPayloadEqualsWholeEncoding) {
  const Message m = SampleFrame();
  auto prefix = EncodePrefix(m.type, m.tag.dump(), m.payload);
  prefix.insert(prefix.end(), m.payload.begin(), m.payload.end());
  EXPECT_EQ(prefix, Encode(m));
}

TEST(Wire, EmptyPayloadAck) {
  Message ack;
  ack.type = MessageType::kAck;
  ack.tag = {{"session_id", "s"}, {"seq", 42}};
  Message out;
  ASSERT_EQ(Decode(Encode(ack), WireLimits{}, out), WireError::kNone);
  EXPECT_EQ(out.type, MessageType::kAck);
  EXPECT_TRUE(out.payload.empty());
}

TEST(Wire, RejectsBadMagic) {
  auto bytes = Encode(SampleFrame());
  bytes[0] ^= 0xFF;
  Message out;
  EXPECT_EQ(Decode(bytes, WireLimits{}, out), WireError::kBadMagic);
}

TEST(Wire, RejectsUnknownVersion) {
  auto bytes = Encode(SampleFrame());
  bytes[4] = 9;
  Message out;
  EXPECT_EQ(Decode(bytes, WireLimits{}, out), WireError::kBadVersion);
}

TEST(Wire, RejectsUnknownTypeAndHeaderLength) {
  auto bytes = Encode(SampleFrame());
  auto bad_type = bytes;
  bad_type[6] = 77;
  Message out;
  EXPECT_EQ(Decode(bad_type, WireLimits{}, out), WireError::kBadType);
  auto bad_len = bytes;
  bad_len[8] = 31;
  EXPECT_EQ(Decode(bad_len, WireLimits{}, out), WireError::kBadHeaderLength);
}

TEST(Wire, RejectsOversizeLengthsBeforeAllocating) {
  auto bytes = Encode(SampleFrame());
  // A payload length of 2^62 must be refused from the header alone.
  auto huge = bytes;
  huge[23] = 0x40;
  Message out;
  EXPECT_EQ(Decode(huge, WireLimits{}, out), WireError::kPayloadTooLong);
  WireHeader h;
  EXPECT_EQ(ParseHeader(huge, WireLimits{}, h), WireError::kPayloadTooLong);
  auto long_tag = bytes;
  long_tag[15] = 0x7F;
  EXPECT_EQ(Decode(long_tag, WireLimits{}, out), WireError::kTagTooLong);
  // Limits are the caller's: a tight limit rejects this small frame too.
  WireLimits tight;
  tight.max_payload_bytes = 8;
  EXPECT_EQ(Decode(bytes, tight, out), WireError::kPayloadTooLong);
}

TEST(Wire, RejectsTruncationAtEveryLength) {
  const auto bytes = Encode(SampleFrame());
  Message out;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    std::span<const std::uint8_t> cut(bytes.data(), n);
    EXPECT_EQ(Decode(cut, WireLimits{}, out), WireError::kTruncated) << "length " << n;
  }
}

TEST(Wire, RejectsTrailingBytes) {
  auto bytes = Encode(SampleFrame());
  bytes.push_back(0);
  Message out;
  EXPECT_EQ(Decode(bytes, WireLimits{}, out), WireError::kTrailingBytes);
}

TEST(Wire, RejectsAnySingleBitFlipInBody) {
  const auto bytes = Encode(SampleFrame());
  Message out;
  // Every flipped bit after the fixed header (tag or payload) must fail the CRC.
  for (std::size_t i = kWireHeaderSize; i < bytes.size(); ++i) {
    auto bad = bytes;
    bad[i] ^= 0x10;
    EXPECT_EQ(Decode(bad, WireLimits{}, out), WireError::kCrcMismatch) << "byte " << i;
  }
  // So must a flip in the CRC field itself and in the reserved word.
  auto bad_crc = bytes;
  bad_crc[25] ^= 1;
  EXPECT_EQ(Decode(bad_crc, WireLimits{}, out), WireError::kCrcMismatch);
}

TEST(Wire, RejectsTagThatIsNotAnObjectWithSessionAndSeq) {
  Message out;
  const std::vector<std::uint8_t> none;
  for (const std::string tag : {"not json", "[1,2]", R"({"seq": 1})", R"({"session_id": "s"})",
                                R"({"session_id": "s", "seq": -1})"}) {
    auto bytes = EncodePrefix(MessageType::kFrame, tag, none);
    EXPECT_EQ(Decode(bytes, WireLimits{}, out), WireError::kBadTag) << tag;
  }
}

TEST(Wire, StatusNamesTheError) {
  const Status s = WireStatus(WireError::kCrcMismatch, "spool/000001.msg");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Code::kDataLoss);
  EXPECT_NE(s.message().find("spool/000001.msg"), std::string::npos);
  EXPECT_NE(s.message().find("CRC32C"), std::string::npos);
}

TEST(FrameTag, FromJsonNamesMissingAndMistypedFields) {
  FrameTag tag;
  nlohmann::json j = SampleFrame().tag;
  j.erase("capture_ns");
  Status s = FrameTag::FromJson(j, tag);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("capture_ns"), std::string::npos);
  j = SampleFrame().tag;
  j["pass"] = "infrared";
  s = FrameTag::FromJson(j, tag);
  EXPECT_NE(s.message().find("tag.pass"), std::string::npos);
  j = SampleFrame().tag;
  j["white_balance"] = {1, 2};
  EXPECT_NE(FrameTag::FromJson(j, tag).message().find("white_balance"), std::string::npos);
  j = SampleFrame().tag;
  j["seq"] = -5;
  EXPECT_NE(FrameTag::FromJson(j, tag).message().find("tag.seq"), std::string::npos);
}

}  // namespace
}  // namespace er
