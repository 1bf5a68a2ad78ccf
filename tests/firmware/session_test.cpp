#include "firmware/session.h"

#include <regex>

#include <gtest/gtest.h>

#include "common/crc32c.h"
#include "test_util.h"

namespace er {
namespace {

TEST(Session, IdIsUtcTimestampAndFourHexDigits) {
  // 2026-12-13 13:17:00 UTC
  const auto t = std::chrono::system_clock::from_time_t(1797167820);
  EXPECT_EQ(MakeSessionId(t, 0x3f2a), "20261213T131700Z-3f2a");
  EXPECT_EQ(MakeSessionId(t, 0x12345), "20261213T131700Z-2345");
  const std::string id = NewSessionId();
  EXPECT_TRUE(std::regex_match(id, std::regex("[0-9]{8}T[0-9]{6}Z-[0-9a-f]{4}"))) << id;
  EXPECT_TRUE(Spool::IsSafeSessionId(id));
}

TEST(Session, RecorderSpoolsStartFramesAttachmentEndWithConsecutiveSeqs) {
  test::TempDir tmp;
  auto spool = test::OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  int notified = 0;
  SessionRecorder rec(*spool, [&] { ++notified; }, "20261213T131700Z-0042");

  RigConfig config;
  config.name = "bench-rig";
  config.source = {{"name", "bench-rig"}};
  ProfileConfig profile;
  profile.passes.push_back({"range", 2, 90.0, 10.0, {}});
  profile.passes.push_back({"colour", 3, 30.0, 0.0, {0, 1}});
  ASSERT_TRUE(rec.Begin(config, "quick", profile).ok());

  FrameTag tag;
  tag.pass = Pass::kColour;
  tag.step_index = 2;
  tag.session_id = "wrong";  // the recorder owns session and seq
  tag.seq = 99;
  const std::vector<std::uint8_t> pixels = test::TestPayload("x", 1, 300);
  ASSERT_TRUE(rec.AddFrame(tag, pixels).ok());
  tag.pass = Pass::kRange;
  ASSERT_TRUE(rec.AddFrame(tag, pixels).ok());
  const std::vector<std::uint8_t> file = {'p', 'l', 'y'};
  ASSERT_TRUE(rec.AddAttachment("ground_truth/mesh.ply", file).ok());
  ASSERT_TRUE(rec.End("complete", "").ok());
  EXPECT_EQ(notified, 5);
  EXPECT_EQ(rec.messages(), 5u);

  auto pending = spool->Pending();
  ASSERT_EQ(pending.size(), 5u);
  std::vector<Message> m(5);
  for (std::size_t i = 0; i < 5; ++i) {
    std::vector<std::uint8_t> bytes;
    ASSERT_TRUE(spool->Read(pending[i], bytes, &m[i]).ok());
    EXPECT_EQ(m[i].seq(), i);
    EXPECT_EQ(m[i].session_id(), "20261213T131700Z-0042");
  }
  EXPECT_EQ(m[0].type, MessageType::kSessionStart);
  EXPECT_EQ(m[0].tag["profile"], "quick");
  EXPECT_EQ(m[0].tag["rig_name"], "bench-rig");
  EXPECT_TRUE(m[0].tag.contains("calibration"));
  EXPECT_TRUE(m[0].tag["started_unix_ms"].is_number_integer());
  ASSERT_EQ(m[0].tag["passes"].size(), 2u);
  EXPECT_EQ(m[0].tag["passes"][0]["start_deg"], 10.0);
  EXPECT_EQ(m[0].tag["passes"][1]["lights"], nlohmann::json::array({0, 1}));
  EXPECT_EQ(nlohmann::json::parse(m[0].payload.begin(), m[0].payload.end()), config.source);

  EXPECT_EQ(m[1].type, MessageType::kFrame);
  FrameTag back;
  ASSERT_TRUE(FrameTag::FromJson(m[1].tag, back).ok());
  EXPECT_EQ(back.seq, 1u);
  EXPECT_EQ(back.step_index, 2);
  EXPECT_EQ(back.payload_crc32c, Crc32c(0, pixels.data(), pixels.size()));
  EXPECT_EQ(m[1].payload, pixels);

  EXPECT_EQ(m[3].type, MessageType::kAttachment);
  EXPECT_EQ(m[3].tag["name"], "ground_truth/mesh.ply");
  EXPECT_EQ(m[3].payload, file);

  EXPECT_EQ(m[4].type, MessageType::kSessionEnd);
  EXPECT_EQ(m[4].tag["status"], "complete");
  EXPECT_EQ(m[4].tag["messages"], 5);
  EXPECT_EQ(m[4].tag["frames"]["colour"], 1);
  EXPECT_EQ(m[4].tag["frames"]["range"], 1);
  EXPECT_EQ(m[4].tag["frames"]["calibration"], 0);
}

}  // namespace
}  // namespace er
