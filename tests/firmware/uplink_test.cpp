#include "firmware/uplink.h"

#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "test_host.h"
#include "test_util.h"

namespace er {
namespace {

namespace fs = std::filesystem;
using test::OpenSpool;
using test::PutTestMessage;
using test::TempDir;
using test::TestHost;

const std::string kSession = "20261213T131700Z-beef";

UplinkOptions Fast(unsigned short port) {
  UplinkOptions o;
  o.port = port;
  o.window = 8;
  o.reconnect_ms = 20;
  o.ack_timeout_ms = 2000;
  return o;
}

// n messages of one session: a start, frames, an end.
void SpoolSession(Spool& spool, std::uint64_t from, std::uint64_t to, std::uint64_t n,
                  std::size_t size = 20000) {
  for (std::uint64_t s = from; s < to; ++s) {
    const MessageType t = s == 0         ? MessageType::kSessionStart
                          : s == n - 1 ? MessageType::kSessionEnd
                                       : MessageType::kFrame;
    ASSERT_TRUE(PutTestMessage(spool, kSession, s, t, size).ok());
  }
}

// Every message arrived intact, and the spool holds nothing.
void ExpectComplete(TestHost& host, Spool& spool, std::uint64_t n) {
  std::lock_guard<std::mutex> lock(host.mu_);
  EXPECT_EQ(host.bad_messages, 0);
  ASSERT_EQ(host.stored.size(), n) << "messages lost";
  for (std::uint64_t s = 0; s < n; ++s) {
    auto it = host.stored.find({kSession, s});
    ASSERT_NE(it, host.stored.end()) << "seq " << s << " never arrived";
    EXPECT_EQ(it->second.payload, test::TestPayload(kSession, s, it->second.payload.size()));
  }
  EXPECT_EQ(spool.PendingCount(), 0u);
}

TEST(Uplink, DeliversEverythingOnceAndNotifyWakesIt) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  TestHost host({});
  const std::uint64_t n = 60;
  SpoolSession(*spool, 0, 20, n);  // spooled before the uplink starts
  Uplink up(*spool, Fast(host.port()));
  ASSERT_TRUE(up.Start().ok());
  ASSERT_TRUE(host.WaitFor([&] { return host.total >= 20; }, 10));
  // The rest arrives while it is connected and idle: only Notify() can wake it.
  for (std::uint64_t s = 20; s < n; ++s) {
    ASSERT_TRUE(PutTestMessage(*spool, kSession, s,
                               s == n - 1 ? MessageType::kSessionEnd : MessageType::kFrame, 20000)
                    .ok());
    up.Notify();
  }
  ASSERT_TRUE(up.WaitDrained(10000));
  up.Stop();
  ExpectComplete(host, *spool, n);
  EXPECT_EQ(host.total, static_cast<int>(n)) << "duplicates on a healthy link";
  EXPECT_EQ(host.connections, 1);
  EXPECT_EQ(up.stats().acked, n);
  EXPECT_FALSE(fs::exists(tmp.path() + "/" + kSession)) << "acked session folder left behind";
}

// The host drops the link on message 40 (before acking it). Afterwards the host's stored set
// must be complete; only messages the rig had in flight (never acked to it) may come twice.
void DropAfter40(bool abrupt) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  TestHost::Options ho;
  ho.close_after = 40;
  ho.abrupt = abrupt;
  TestHost host(ho);
  const std::uint64_t n = 100;
  SpoolSession(*spool, 0, n, n);
  Uplink up(*spool, Fast(host.port()));
  ASSERT_TRUE(up.Start().ok());
  ASSERT_TRUE(up.WaitDrained(15000));
  up.Stop();
  ExpectComplete(host, *spool, n);
  std::lock_guard<std::mutex> lock(host.mu_);
  EXPECT_EQ(host.connections, 2);
  EXPECT_EQ(up.stats().disconnects, 1u);
  EXPECT_EQ(up.stats().acked, n);
  int duplicates = 0;
  for (const auto& [key, count] : host.received) {
    if (count > 1) {
      ++duplicates;
      // After a clean shutdown every ack the host wrote reaches the rig; after a crash (RST)
      // acks in flight are lost and those messages are legitimately sent again.
      if (!abrupt) {
        EXPECT_FALSE(host.acked_before_close.count(key))
            << "seq " << key.second << " was acked before the drop but sent again";
      }
    }
    EXPECT_LE(count, 2) << "seq " << key.second;
  }
  EXPECT_TRUE(host.received.at({kSession, 39}) == 2) << "message 40 was never acked: resend it";
  // Only what was in flight at the drop may come twice: at most one window.
  EXPECT_LE(duplicates, Fast(0).window);
  EXPECT_EQ(host.total, static_cast<int>(n) + duplicates);
}

TEST(Uplink, ReconnectsAfterTheHostShutsTheLinkAndResendsOnlyTheUnacked) { DropAfter40(false); }
TEST(Uplink, ReconnectsAfterTheHostResetsTheLinkAndLosesNothing) { DropAfter40(true); }

TEST(Uplink, HostAbsentAtFirstGetsEverythingWhenItAppears) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  const unsigned short port = TestHost::FreePort();
  const std::uint64_t n = 30;
  SpoolSession(*spool, 0, n, n, 5000);
  Uplink up(*spool, Fast(port));
  ASSERT_TRUE(up.Start().ok());
  EXPECT_FALSE(up.WaitDrained(300));
  EXPECT_EQ(spool->PendingCount(), n) << "nothing may be lost while the host is away";
  EXPECT_FALSE(up.connected());
  TestHost::Options ho;
  ho.port = port;
  TestHost host(ho);
  ASSERT_TRUE(up.WaitDrained(10000));
  up.Stop();
  ExpectComplete(host, *spool, n);
  EXPECT_EQ(host.total, static_cast<int>(n));
}

TEST(Uplink, SilentPeerIsDetectedAndEverythingIsResent) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  TestHost::Options ho;
  ho.silent = true;
  TestHost host(ho);
  const std::uint64_t n = 12;
  SpoolSession(*spool, 0, n, n, 2000);
  UplinkOptions o = Fast(host.port());
  o.ack_timeout_ms = 250;
  Uplink up(*spool, o);
  ASSERT_TRUE(up.Start().ok());
  // The window fills, no ack comes: the uplink must give up on this connection by itself.
  ASSERT_TRUE(host.WaitFor([&] { return host.connections >= 2; }, 5));
  EXPECT_GE(up.stats().disconnects, 1u);
  EXPECT_EQ(spool->PendingCount(), n);
  {
    std::lock_guard<std::mutex> lock(host.mu_);
    EXPECT_LE(host.received.size(), static_cast<std::size_t>(o.window)) << "window not kept";
  }
  host.SetSilent(false);
  ASSERT_TRUE(up.WaitDrained(10000));
  up.Stop();
  ExpectComplete(host, *spool, n);
}

TEST(Uplink, CorruptSpoolFileIsNeverSent) {
  TempDir tmp;
  auto spool = OpenSpool(tmp.path());
  const std::uint64_t n = 10;
  SpoolSession(*spool, 0, n, n, 3000);
  {
    std::fstream f(tmp.path() + "/" + kSession + "/" + Spool::FileName(4),
                   std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\0');
    f.put('\1');
  }
  TestHost host({});
  Uplink up(*spool, Fast(host.port()));
  ASSERT_TRUE(up.Start().ok());
  ASSERT_TRUE(up.WaitDrained(10000));
  up.Stop();
  std::lock_guard<std::mutex> lock(host.mu_);
  EXPECT_EQ(host.stored.size(), n - 1);
  EXPECT_FALSE(host.stored.count({kSession, 4}));
  EXPECT_EQ(host.bad_messages, 0);
  EXPECT_TRUE(fs::exists(tmp.path() + "/corrupt/" + kSession + "_" + Spool::FileName(4)));
}

TEST(Uplink, OptionsCheckNamesTheField) {
  UplinkOptions o;
  o.port = 0;
  EXPECT_NE(o.Check().message().find("uplink.port"), std::string::npos);
  o.port = 7700;
  o.window = 0;
  EXPECT_NE(o.Check().message().find("uplink.window"), std::string::npos);
  o.window = 16;
  // HOST:PORT in the host would resolve as a name and retry for ever.
  for (const char* bad : {"rig-host:7700", "127.0.0.1:7700", "[::1]", "[::1]:7700", "a b"}) {
    o.host = bad;
    const Status s = o.Check();
    EXPECT_EQ(s.code(), Code::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find("uplink.port"), std::string::npos) << s.message();
  }
  for (const char* good : {"127.0.0.1", "::1", "fe80::1", "workstation.local"}) {
    o.host = good;
    EXPECT_TRUE(o.Check().ok()) << good;
  }
  UplinkConfig c;
  c.window = 5;
  c.ack_timeout_ms = 123;
  EXPECT_EQ(UplinkOptions::FromConfig(c).window, 5);
  EXPECT_EQ(UplinkOptions::FromConfig(c).ack_timeout_ms, 123);
}

}  // namespace
}  // namespace er
