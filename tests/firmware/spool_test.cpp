#include "firmware/spool.h"

#include <fcntl.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/atomic_file.h"
#include "test_util.h"

namespace er {
namespace {

namespace fs = std::filesystem;
using test::OpenSpool;
using test::PutTestMessage;
using test::TempDir;

const std::string kS1 = "20261213T131700Z-3f2a";
const std::string kS2 = "20261213T131705Z-0001";

std::vector<std::pair<std::string, std::uint64_t>> Keys(const std::vector<SpoolEntry>& v) {
  std::vector<std::pair<std::string, std::uint64_t>> out;
  for (const auto& e : v) out.emplace_back(e.session_id, e.seq);
  return out;
}

void SetMtime(const std::string& path, std::time_t secs) {
  timespec ts[2] = {{secs, 0}, {secs, 0}};
  ASSERT_EQ(utimensat(AT_FDCWD, path.c_str(), ts, 0), 0);
}

TEST(Spool, PutWritesTheExactWireBytesUnderSessionAndSeq) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 7).ok());
  const std::string path = tmp.path() + "/" + kS1 + "/000000000007.msg";
  ASSERT_TRUE(fs::exists(path));
  std::string bytes;
  ASSERT_TRUE(ReadFile(path, bytes).ok());
  Message m;
  ASSERT_EQ(Decode({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()},
                   WireLimits{}, m),
            WireError::kNone);
  EXPECT_EQ(m.session_id(), kS1);
  EXPECT_EQ(m.seq(), 7u);
  EXPECT_EQ(m.payload, test::TestPayload(kS1, 7, 1000));
  // The same seq twice is a bug upstream, not something to overwrite.
  EXPECT_FALSE(PutTestMessage(*spool, kS1, 7).ok());
  EXPECT_FALSE(PutTestMessage(*spool, "../evil", 1).ok());
  EXPECT_FALSE(PutTestMessage(*spool, "corrupt", 1).ok());
}

TEST(Spool, PendingIsSessionsInCreationOrderThenSeq) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  // kS2 is created first although its id sorts after kS1: creation order wins.
  ASSERT_TRUE(PutTestMessage(*spool, kS2, 1).ok());
  ASSERT_TRUE(PutTestMessage(*spool, kS2, 0).ok());
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 0).ok());
  ASSERT_TRUE(PutTestMessage(*spool, kS2, 2).ok());
  using K = std::pair<std::string, std::uint64_t>;
  EXPECT_EQ(Keys(spool->Pending()),
            (std::vector<K>{{kS2, 0}, {kS2, 1}, {kS2, 2}, {kS1, 0}}));
  EXPECT_EQ(spool->PendingCount(), 4u);
}

TEST(Spool, AckRemovesTheFileAndTheFolderAfterTheEnd) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 0, MessageType::kSessionStart).ok());
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 1).ok());
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 2, MessageType::kSessionEnd, 0).ok());
  const std::string sdir = tmp.path() + "/" + kS1;

  ASSERT_TRUE(spool->Ack(kS1, 1).ok());
  EXPECT_FALSE(fs::exists(sdir + "/000000000001.msg"));
  EXPECT_EQ(spool->Ack(kS1, 1).code(), Code::kNotFound);  // a duplicate ack changes nothing
  ASSERT_TRUE(spool->Ack(kS1, 0).ok());
  EXPECT_TRUE(fs::exists(sdir)) << "the session end is not acknowledged yet";
  ASSERT_TRUE(spool->Ack(kS1, 2).ok());
  EXPECT_FALSE(fs::exists(sdir));
  EXPECT_EQ(spool->PendingCount(), 0u);
}

TEST(Spool, FolderOfARunningSessionStaysWhenEmpty) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 0, MessageType::kSessionStart).ok());
  ASSERT_TRUE(spool->Ack(kS1, 0).ok());
  EXPECT_TRUE(fs::exists(tmp.path() + "/" + kS1));
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 1).ok());
  EXPECT_EQ(spool->PendingCount(), 1u);
}

TEST(Spool, RestartRecoversLeftoversAndKeepsOrder) {
  TempDir tmp;
  {
    auto spool = OpenSpool(tmp.path());
    ASSERT_TRUE(spool);
    for (std::uint64_t s = 0; s < 3; ++s) ASSERT_TRUE(PutTestMessage(*spool, kS1, s).ok());
    for (std::uint64_t s = 0; s < 2; ++s) ASSERT_TRUE(PutTestMessage(*spool, kS2, s).ok());
  }
  // kS2 is the older session on disk (its id sorts later), so mtimes must decide.
  for (std::uint64_t s = 0; s < 3; ++s)
    SetMtime(tmp.path() + "/" + kS1 + "/" + Spool::FileName(s), 2'000'000'000);
  for (std::uint64_t s = 0; s < 2; ++s)
    SetMtime(tmp.path() + "/" + kS2 + "/" + Spool::FileName(s), 1'900'000'000);
  // What a crash in the middle of WriteFileAtomic leaves, and a session whose files were all
  // acknowledged before the crash.
  const std::string tmp1 = tmp.path() + "/" + kS1 + "/000000000003.msg.tmp.123.0";
  const std::string tmp2 = tmp.path() + "/stray.tmp.9.9";
  ASSERT_TRUE(WriteFileAtomic(tmp1, std::string("half a frame")).ok());
  ASSERT_TRUE(WriteFileAtomic(tmp2, std::string("x")).ok());
  fs::create_directories(tmp.path() + "/20200101T000000Z-dead");

  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  EXPECT_FALSE(fs::exists(tmp1));
  EXPECT_FALSE(fs::exists(tmp2));
  EXPECT_FALSE(fs::exists(tmp.path() + "/20200101T000000Z-dead"));
  using K = std::pair<std::string, std::uint64_t>;
  EXPECT_EQ(Keys(spool->Pending()),
            (std::vector<K>{{kS2, 0}, {kS2, 1}, {kS1, 0}, {kS1, 1}, {kS1, 2}}));
  std::vector<std::uint8_t> bytes;
  Message m;
  for (const SpoolEntry& e : spool->Pending()) {
    ASSERT_TRUE(spool->Read(e, bytes, &m).ok());
    EXPECT_EQ(m.payload, test::TestPayload(e.session_id, e.seq, 1000));
  }
  // New sessions of this run come after what was left.
  ASSERT_TRUE(PutTestMessage(*spool, "20000101T000000Z-aaaa", 0).ok());
  EXPECT_EQ(spool->Pending().back().session_id, "20000101T000000Z-aaaa");
}

TEST(Spool, CorruptFileIsQuarantinedNotSentNotDeleted) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  for (std::uint64_t s = 0; s < 3; ++s) ASSERT_TRUE(PutTestMessage(*spool, kS1, s).ok());
  const std::string victim = tmp.path() + "/" + kS1 + "/000000000001.msg";
  {
    std::fstream f(victim, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(500);
    const char c = static_cast<char>(f.get());
    f.seekp(500);
    f.put(static_cast<char>(c ^ 0xFF));  // one flipped byte in the payload
  }
  std::vector<std::uint8_t> bytes;
  Message m;
  auto pending = spool->Pending();
  ASSERT_EQ(pending.size(), 3u);
  EXPECT_TRUE(spool->Read(pending[0], bytes, &m).ok());
  Status s = spool->Read(pending[1], bytes, &m);
  EXPECT_EQ(s.code(), Code::kDataLoss) << s.ToString();
  EXPECT_TRUE(bytes.empty());
  EXPECT_FALSE(fs::exists(victim));
  EXPECT_TRUE(fs::exists(tmp.path() + "/corrupt/" + kS1 + "_000000000001.msg"));
  EXPECT_EQ(spool->PendingCount(), 2u);
  EXPECT_TRUE(spool->Read(pending[2], bytes, &m).ok());
}

TEST(Spool, FileWithABadHeaderIsQuarantinedAtOpen) {
  TempDir tmp;
  fs::create_directories(tmp.path() + "/" + kS1);
  ASSERT_TRUE(WriteFileAtomic(tmp.path() + "/" + kS1 + "/000000000000.msg",
                              std::string("not a wire message at all, no magic here"))
                  .ok());
  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  EXPECT_EQ(spool->PendingCount(), 0u);
  EXPECT_TRUE(fs::exists(tmp.path() + "/corrupt/" + kS1 + "_000000000000.msg"));
}

TEST(Spool, FileWhoseTagNamesAnotherMessageIsCorrupt) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 0).ok());
  ASSERT_TRUE(PutTestMessage(*spool, kS1, 1).ok());
  fs::copy_file(tmp.path() + "/" + kS1 + "/000000000000.msg",
                tmp.path() + "/" + kS1 + "/000000000001.msg",
                fs::copy_options::overwrite_existing);
  std::vector<std::uint8_t> bytes;
  EXPECT_EQ(spool->Read(spool->Pending()[1], bytes, nullptr).code(), Code::kDataLoss);
  EXPECT_EQ(spool->PendingCount(), 1u);
}

TEST(Spool, FullDiskFailsThePutAndWritesNothing) {
  TempDir tmp;
  SpoolOptions o;
  o.dir = tmp.path();
  o.min_free_bytes = 1ull << 62;  // more than any disk: the check must refuse
  std::unique_ptr<Spool> spool;
  ASSERT_TRUE(Spool::Open(o, spool).ok());
  Status s = PutTestMessage(*spool, kS1, 0);
  EXPECT_EQ(s.code(), Code::kIo);
  EXPECT_NE(s.message().find("disk full"), std::string::npos) << s.message();
  EXPECT_EQ(spool->PendingCount(), 0u);
  EXPECT_FALSE(fs::exists(tmp.path() + "/" + kS1 + "/000000000000.msg"));
}

}  // namespace
}  // namespace er
