// The Receiver on 127.0.0.1:0 fed by a test client over a real socket.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <asio.hpp>

#include "common/dataset.h"
#include "host/receive/receiver.h"
#include "tests/dataset/synthetic_capture.h"

namespace er {
namespace {
namespace fs = std::filesystem;
using testing::MakeCapture;
using testing::SyntheticCapture;
using testing::TempDir;

// A blocking client with timeouts on every read.
class Client {
 public:
  explicit Client(std::uint16_t port) : socket_(io_) {
    socket_.connect({asio::ip::make_address("127.0.0.1"), port});
  }
  bool Send(std::span<const std::uint8_t> bytes) {
    asio::error_code ec;
    asio::write(socket_, asio::buffer(bytes.data(), bytes.size()), ec);
    return !ec;
  }
  bool Send(const Message& m) { return Send(Encode(m)); }
  void ShutdownSend() {
    asio::error_code ec;
    socket_.shutdown(asio::socket_base::shutdown_send, ec);
  }
  // One ack; false on timeout, close or a malformed ack.
  bool ReadAck(Message& ack, int timeout_ms = 5000) {
    std::uint8_t header[kWireHeaderSize];
    if (!ReadExact(header, sizeof header, timeout_ms)) return false;
    WireHeader h;
    if (ParseHeader(header, WireLimits{}, h) != WireError::kNone) return false;
    std::vector<std::uint8_t> body(h.tag_len + h.payload_len);
    if (!ReadExact(body.data(), body.size(), timeout_ms)) return false;
    const std::span<const std::uint8_t> b(body);
    return FinishMessage(h, b.first(h.tag_len), b.subspan(h.tag_len), ack) == WireError::kNone &&
           ack.type == MessageType::kAck;
  }
  // The receiver closed this connection (EOF or reset) within the timeout, sending nothing.
  bool ClosedByPeer(int timeout_ms = 5000) {
    std::uint8_t byte;
    pollfd p{socket_.native_handle(), POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    const ssize_t n = ::recv(socket_.native_handle(), &byte, 1, 0);
    return n == 0 || (n < 0 && errno == ECONNRESET);
  }

 private:
  bool ReadExact(std::uint8_t* p, std::size_t n, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (n > 0) {
      const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                            deadline - std::chrono::steady_clock::now())
                                            .count());
      pollfd pfd{socket_.native_handle(), POLLIN, 0};
      if (left <= 0 || ::poll(&pfd, 1, left) <= 0) return false;
      const ssize_t got = ::recv(socket_.native_handle(), p, n, 0);
      if (got <= 0) return false;
      p += got;
      n -= static_cast<std::size_t>(got);
    }
    return true;
  }

  asio::io_context io_;
  asio::ip::tcp::socket socket_;
};

class ReceiverTest : public ::testing::Test {
 protected:
  void Start(ReceiverOptions o = {}) {
    o.listen = "127.0.0.1:0";
    o.out_dir = tmp_.path();
    o.on_listening = [this](std::uint16_t p) { reported_port_ = p; };
    rx_ = std::make_unique<Receiver>(o);
    thread_ = std::thread([this] {
      status_ = rx_->Run();
      done_ = true;
    });
    for (int i = 0; i < 500 && rx_->BoundPort() == 0 && !done_; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    port_ = rx_->BoundPort();
    ASSERT_NE(port_, 0) << status_.ToString();
  }
  void TearDown() override {
    if (!rx_) return;
    rx_->Stop();
    thread_.join();
  }
  bool WaitDone(int timeout_ms) {
    for (int i = 0; i < timeout_ms / 10 && !done_; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return done_;
  }
  std::string Dir(const SyntheticCapture& c) const { return tmp_.path() + "/" + c.spec.session_id; }
  static int Lines(const std::string& path) {
    std::ifstream in(path);
    int n = 0;
    for (std::string l; std::getline(in, l);) ++n;
    return n;
  }

  TempDir tmp_;
  std::unique_ptr<Receiver> rx_;
  std::thread thread_;
  std::atomic<bool> done_{false};
  std::atomic<std::uint16_t> reported_port_{0};
  Status status_;
  std::uint16_t port_ = 0;
};

TEST_F(ReceiverTest, StoresASessionAndAcksEachMessageOnlyOnceItIsOnDisk) {
  Start();
  EXPECT_EQ(reported_port_.load(), port_);
  const SyntheticCapture c = MakeCapture();
  Client client(port_);
  // Everything at once, as a rig with a large window does; each ack is checked as it arrives.
  for (const Message& m : c.messages) ASSERT_TRUE(client.Send(m));
  int frames = 0;
  for (const Message& m : c.messages) {
    Message ack;
    ASSERT_TRUE(client.ReadAck(ack)) << "no ack for seq " << m.seq();
    EXPECT_EQ(ack.seq(), m.seq());
    EXPECT_EQ(ack.session_id(), c.spec.session_id);
    const std::string dir = Dir(c);
    switch (m.type) {
      case MessageType::kSessionStart:
        EXPECT_TRUE(fs::exists(dir + "/capture.json"));
        EXPECT_TRUE(fs::exists(dir + "/rig-config.json"));
        break;
      case MessageType::kFrame: {
        FrameTag t;
        ASSERT_TRUE(FrameTag::FromJson(m.tag, t).ok());
        EXPECT_TRUE(fs::exists(dir + "/" + FrameFileName(t))) << FrameFileName(t);
        EXPECT_GE(Lines(dir + "/tags.jsonl"), ++frames);
        break;
      }
      case MessageType::kAttachment:
        EXPECT_TRUE(fs::exists(dir + "/" + m.tag["name"].get<std::string>()));
        break;
      default: break;
    }
  }
  Dataset d;
  ASSERT_TRUE(OpenDataset(Dir(c), d).ok());
  EXPECT_EQ(d.summary.status, "complete");
  EXPECT_TRUE(d.problems.empty()) << d.problems.front();
  EXPECT_EQ(d.tags.size(), c.frame_tags.size());
  EXPECT_EQ(rx_->Stats().frames, c.frame_tags.size());
}

TEST_F(ReceiverTest, DuplicateIsAckedAgainAndStoredOnce) {
  Start();
  const SyntheticCapture c = MakeCapture();
  Client client(port_);
  Message ack;
  ASSERT_TRUE(client.Send(c.messages[0]) && client.ReadAck(ack));
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(client.Send(c.messages[3]));
    ASSERT_TRUE(client.ReadAck(ack));
    EXPECT_EQ(ack.seq(), c.messages[3].seq());
  }
  EXPECT_EQ(Lines(Dir(c) + "/tags.jsonl"), 1);
  EXPECT_EQ(rx_->Stats().duplicates, 1u);
}

TEST_F(ReceiverTest, ConflictingDuplicateIsNotAcked) {
  Start();
  const SyntheticCapture c = MakeCapture();
  Client client(port_);
  Message ack;
  ASSERT_TRUE(client.Send(c.messages[0]) && client.ReadAck(ack));
  ASSERT_TRUE(client.Send(c.messages[3]) && client.ReadAck(ack));
  FrameTag t;
  ASSERT_TRUE(FrameTag::FromJson(c.messages[3].tag, t).ok());
  std::vector<std::uint8_t> other = c.messages[3].payload;
  other.back() ^= 0x5A;
  t.payload_crc32c = testing::Crc(other);
  ASSERT_TRUE(client.Send(testing::FrameMessage(t, other)));
  EXPECT_TRUE(client.ClosedByPeer());
  EXPECT_EQ(rx_->Stats().store_errors, 1u);
  EXPECT_EQ(Lines(Dir(c) + "/tags.jsonl"), 1);
}

// Each case turns a good session-start message into bytes the decoder must reject.
struct Rejection {
  const char* name;
  WireError expected;
  std::function<void(std::vector<std::uint8_t>&)> spoil;
  bool half_close = false;  // the client stops sending (a truncated message)
};

void Put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = (v >> (8 * i)) & 0xFF;
}

class ReceiverRejects : public ReceiverTest, public ::testing::WithParamInterface<Rejection> {};

TEST_P(ReceiverRejects, ClosesTheConnectionStoresNothingAndServesTheNext) {
  Start();
  const SyntheticCapture c = MakeCapture();
  std::vector<std::uint8_t> bytes = Encode(c.messages[0]);
  GetParam().spoil(bytes);
  {
    Client bad(port_);
    ASSERT_TRUE(bad.Send(bytes));
    if (GetParam().half_close) bad.ShutdownSend();
    EXPECT_TRUE(bad.ClosedByPeer()) << GetParam().name;
  }
  EXPECT_FALSE(fs::exists(Dir(c))) << GetParam().name;
  EXPECT_EQ(rx_->Stats().rejected, 1u);
  EXPECT_EQ(rx_->Stats().last_rejection, GetParam().expected)
      << WireErrorName(rx_->Stats().last_rejection);
  Client good(port_);
  Message ack;
  ASSERT_TRUE(good.Send(c.messages[0]));
  ASSERT_TRUE(good.ReadAck(ack)) << GetParam().name;
  EXPECT_TRUE(fs::exists(Dir(c) + "/capture.json"));
}

INSTANTIATE_TEST_SUITE_P(
    WireErrors, ReceiverRejects,
    ::testing::Values(
        Rejection{"BadMagic", WireError::kBadMagic, [](auto& b) { b[0] ^= 0xFF; }},
        Rejection{"BadVersion", WireError::kBadVersion, [](auto& b) { b[4] = 9; }},
        Rejection{"BadHeaderLength", WireError::kBadHeaderLength, [](auto& b) { Put32(b, 8, 40); }},
        // Header only, announcing 1 TiB: rejected before anything is allocated or read.
        Rejection{"OversizePayload", WireError::kPayloadTooLong,
                  [](auto& b) {
                    b.resize(kWireHeaderSize);
                    b[16 + 5] = 1;
                  }},
        Rejection{"OversizeTag", WireError::kTagTooLong,
                  [](auto& b) {
                    b.resize(kWireHeaderSize);
                    Put32(b, 12, 1u << 30);
                  }},
        Rejection{"Truncated", WireError::kTruncated, [](auto& b) { b.resize(b.size() / 2); }, true},
        Rejection{"TruncatedHeader", WireError::kTruncated, [](auto& b) { b.resize(20); }, true},
        Rejection{"CrcMismatch", WireError::kCrcMismatch, [](auto& b) { b.back() ^= 0x01; }},
        Rejection{"BadTag", WireError::kBadTag,
                  [](auto& b) {
                    const std::string tag = "{\"seq\": 0}";  // no session_id
                    b = EncodePrefix(MessageType::kSessionStart, tag, {});
                  }}),
    [](const ::testing::TestParamInfo<Rejection>& info) { return std::string(info.param.name); });

TEST_F(ReceiverTest, NewConnectionReplacesAStalledOne) {
  Start();
  const SyntheticCapture c = MakeCapture();
  Client stalled(port_);
  const std::vector<std::uint8_t> bytes = Encode(c.messages[0]);
  ASSERT_TRUE(stalled.Send(std::span(bytes).first(10)));  // a rig that died mid-header
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  Client fresh(port_);
  Message ack;
  ASSERT_TRUE(fresh.Send(c.messages[0]));
  ASSERT_TRUE(fresh.ReadAck(ack));
  EXPECT_EQ(ack.seq(), 0u);
  EXPECT_TRUE(stalled.ClosedByPeer());
}

TEST_F(ReceiverTest, OnceStopsAfterTheSessionEnd) {
  ReceiverOptions o;
  o.once = true;
  Start(o);
  const SyntheticCapture c = MakeCapture();
  Client client(port_);
  for (const Message& m : c.messages) {
    Message ack;
    ASSERT_TRUE(client.Send(m) && client.ReadAck(ack));
  }
  ASSERT_TRUE(WaitDone(5000));
  EXPECT_TRUE(status_.ok()) << status_.ToString();
}

TEST_F(ReceiverTest, IdleTimeoutStops) {
  ReceiverOptions o;
  o.idle_timeout_s = 0.2;
  Start(o);
  ASSERT_TRUE(WaitDone(5000));
  EXPECT_TRUE(status_.ok()) << status_.ToString();
}

TEST(ReceiverOptions, BadAddressesAndBusyPorts) {
  std::string host;
  std::uint16_t port = 1;
  EXPECT_TRUE(ParseHostPort("127.0.0.1:0", host, port).ok());
  EXPECT_EQ(port, 0);
  EXPECT_TRUE(ParseHostPort("[::1]:7700", host, port).ok());
  EXPECT_EQ(host, "::1");
  for (const char* bad : {"", "7700", "host:", ":7700", "h:70000", "h:12x", "::1:7700"})
    EXPECT_FALSE(ParseHostPort(bad, host, port).ok()) << bad;

  TempDir tmp;
  ReceiverOptions o;
  o.out_dir = tmp.path();
  o.listen = "127.0.0.1:0";
  std::atomic<std::uint16_t> bound{0};
  o.on_listening = [&](std::uint16_t p) { bound = p; };
  Receiver first(o);
  std::thread t([&] { (void)first.Run(); });
  for (int i = 0; i < 1000 && bound == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (bound == 0) {
    first.Stop();
    t.join();
    FAIL() << "the first receiver did not listen";
  }
  ReceiverOptions busy = o;
  busy.listen = "127.0.0.1:" + std::to_string(bound.load());
  busy.on_listening = nullptr;
  Receiver second(busy);
  EXPECT_EQ(second.Run().code(), Code::kIo);
  first.Stop();
  t.join();
}

}  // namespace
}  // namespace er
