// The spool writer thread: back-pressure instead of drops, counts only of durable messages, and
// a write that fails mid-scan faults the scan and keeps everything written before it (a real
// EFBIG from RLIMIT_FSIZE, set while the scan runs).
#include "firmware/spool_writer.h"

#include <signal.h>
#include <sys/resource.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "firmware/sequencer.h"
#include "test_rig.h"

namespace er {
namespace {

std::vector<std::uint8_t> Bytes(std::size_t n, std::uint8_t v) {
  return std::vector<std::uint8_t>(n, v);
}

std::vector<std::uint8_t> Prefix(MessageType type, const std::string& session, std::uint64_t seq,
                                 const std::vector<std::uint8_t>& payload) {
  return EncodePrefix(type, nlohmann::json{{"session_id", session}, {"seq", seq}}.dump(), payload);
}

TEST(SpoolWriter, WritesEverythingInOrderAndFlushWaitsForDurability) {
  test::TempDir tmp;
  auto spool = test::OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  SpoolWriterOptions o;
  o.max_queued_messages = 2;  // a small queue: most Submits wait for room
  std::atomic<int> durable{0};
  {
    SpoolWriter w(*spool, o);
    for (std::uint64_t seq = 0; seq < 20; ++seq) {
      auto payload = Bytes(50'000, static_cast<std::uint8_t>(seq));
      auto prefix = Prefix(MessageType::kFrame, "s-1", seq, payload);
      ASSERT_TRUE(w.Submit("s-1", seq, MessageType::kFrame, std::move(prefix), std::move(payload),
                           [&] { ++durable; })
                      .ok());
    }
    ASSERT_TRUE(w.Flush().ok());
    EXPECT_EQ(durable.load(), 20) << "Flush returned before every message was durable";
    EXPECT_EQ(spool->PendingCount(), 20u);
  }
  const auto pending = spool->Pending();
  ASSERT_EQ(pending.size(), 20u);
  for (std::uint64_t i = 0; i < pending.size(); ++i) {
    std::vector<std::uint8_t> bytes;
    Message m;
    ASSERT_TRUE(spool->Read(pending[i], bytes, &m).ok());
    EXPECT_EQ(m.seq(), i);
    ASSERT_EQ(m.payload.size(), 50'000u);
    EXPECT_EQ(m.payload[0], static_cast<std::uint8_t>(i));
  }
}

TEST(SpoolWriter, AFailedWriteIsReturnedDropsWhatQueuedBehindAndNamesWhereToResume) {
  test::TempDir tmp;
  auto spool = test::OpenSpool(tmp.path());
  ASSERT_TRUE(spool);
  SpoolWriter w(*spool);
  auto submit = [&](std::uint64_t seq) {
    auto payload = Bytes(100, 1);
    auto prefix = Prefix(MessageType::kFrame, "s-2", seq, payload);
    return w.Submit("s-2", seq, MessageType::kFrame, std::move(prefix), std::move(payload));
  };
  ASSERT_TRUE(submit(0).ok());
  ASSERT_TRUE(submit(1).ok());
  ASSERT_TRUE(w.Flush().ok());
  // seq 1 again: the spool refuses a second copy; that is the writer's failure here.
  ASSERT_TRUE(submit(1).ok());
  Status s = w.Flush();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("already spooled"), std::string::npos) << s.ToString();
  EXPECT_FALSE(submit(2).ok()) << "a writer with an error takes nothing more";
  EXPECT_EQ(w.ClearError(), 1u);
  ASSERT_TRUE(submit(2).ok());
  ASSERT_TRUE(w.Flush().ok());
  EXPECT_EQ(spool->PendingCount(), 3u);
}

// RLIMIT_FSIZE makes the kernel refuse (EFBIG) any write past `bytes` in this process; SIGXFSZ
// is ignored meanwhile so the refusal is a plain error. Restored on destruction.
class FileSizeLimit {
 public:
  FileSizeLimit() {
    getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = signal(SIGXFSZ, SIG_IGN);
  }
  void Set(rlim_t bytes) {
    rlimit r = old_;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  sighandler_t old_handler_ = SIG_DFL;
};

TEST(SpoolWriter, AWriteFailureMidScanFaultsTheScanAndKeepsWhatWasWritten) {
  test::SimRig rig;
  rig.Open();
  if (HasFatalFailure()) return;
  FileSizeLimit limit;
  std::atomic<bool> abort{false};
  Sequencer seq(rig.config, rig.devices, rig.clock, *rig.spool, {}, abort);
  seq.SetFrameObserver([&](const FrameTag& t) {
    if (t.step_index != 3) return;
    // Let the start and colour frames 0..2 become durable, then no frame fits any more (a
    // 160x120 frame is 57 kB); small messages (the session end) still do.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (rig.spool->PendingCount() < 4 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    limit.Set(16 << 10);
  });
  const ScanResult r = seq.Run("long");
  limit.Set(RLIM_INFINITY);

  EXPECT_EQ(r.state, ScanState::kFault);
  EXPECT_EQ(r.ExitCode(), 1);
  EXPECT_NE(r.reason.find("spool"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("File too large"), std::string::npos) << r.reason;
  // Frame 3 was queued when the limit came: written or not, depending on the writer's timing.
  EXPECT_GE(r.frames.colour, 3);
  EXPECT_LE(r.frames.colour, 4);
  EXPECT_LT(r.frames.colour, 40) << "the scan went on after the failure";

  // What the spool holds is seqs 0..n-1 without a gap, each intact, ending with the session end
  // that accounts for exactly the durable frames.
  const auto pending = rig.spool->Pending();
  ASSERT_FALSE(pending.empty());
  int colour = 0;
  Message last;
  for (std::uint64_t i = 0; i < pending.size(); ++i) {
    std::vector<std::uint8_t> bytes;
    Message m;
    Status s = rig.spool->Read(pending[i], bytes, &m);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(m.seq(), i) << "a gap in the spooled sequence";
    if (m.type == MessageType::kFrame) {
      FrameTag t;
      ASSERT_TRUE(FrameTag::FromJson(m.tag, t).ok());
      EXPECT_EQ(t.step_index, colour) << "frames kept in order";
      ++colour;
    }
    last = std::move(m);
  }
  EXPECT_EQ(colour, r.frames.colour);
  EXPECT_EQ(r.messages, pending.size());
  ASSERT_EQ(last.type, MessageType::kSessionEnd);
  EXPECT_EQ(last.tag["status"], "fault");
  EXPECT_EQ(last.tag["frames"]["colour"], r.frames.colour);
  EXPECT_EQ(last.tag["messages"], pending.size());
  // No half-written file left behind.
  for (const auto& e : std::filesystem::recursive_directory_iterator(rig.spool->dir()))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  // The rig is left safe.
  EXPECT_FALSE(rig.world->LineAsserted(rig.config.turntable.enable_line)) << "motor still enabled";
  for (const LightConfig& l : rig.config.lights) EXPECT_FALSE(rig.world->LightOn(l.id));
}

}  // namespace
}  // namespace er
