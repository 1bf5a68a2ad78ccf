#pragma once
// A tiny host for the uplink tests: an asio server on 127.0.0.1 that checks every message
// (header, CRC, tag), records it, acks it (unless told to be silent), and can drop the
// connection after the n-th message it received, before acking that one.
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <asio.hpp>

#include "common/wire.h"

namespace er::test {

class TestHost {
 public:
  using Key = std::pair<std::string, std::uint64_t>;
  struct Options {
    unsigned short port = 0;     // 0: any free port
    int close_after = -1;        // drop the connection on receiving this many messages in all
    // How to drop it: false = shut down our side (acks already written still arrive, as when
    // `etex receive` exits cleanly), true = close at once (unread data makes it an RST, and acks
    // still in flight are lost, as when the host crashes).
    bool abrupt = false;
    bool silent = false;         // receive but never ack
  };

  explicit TestHost(Options o) : opt_(o), acceptor_(io_) {
    asio::ip::tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), o.port);
    acceptor_.open(ep.protocol());
    acceptor_.set_option(asio::socket_base::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen();
    port_ = acceptor_.local_endpoint().port();
    Accept();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~TestHost() {
    asio::post(io_, [this] {
      asio::error_code ec;
      acceptor_.close(ec);
      for (auto& w : conns_)
        if (auto c = w.lock()) c->socket.close(ec);
      io_.stop();
    });
    thread_.join();
  }

  // A port that is free now (bound to port 0 and released), for a host that appears later.
  static unsigned short FreePort() {
    asio::io_context io;
    asio::ip::tcp::acceptor a(io, {asio::ip::make_address("127.0.0.1"), 0});
    return a.local_endpoint().port();
  }

  unsigned short port() const { return port_; }
  void SetSilent(bool s) {
    std::lock_guard<std::mutex> lock(mu_);
    opt_.silent = s;
  }

  // Waits (real time) until pred() holds under the lock, or the timeout.
  bool WaitFor(const std::function<bool()>& pred, double timeout_s) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), pred);
  }

  // Everything below is read under the lock (or after the uplink stopped).
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<Key, int> received;       // how often each message arrived
  std::map<Key, Message> stored;     // the first copy of each, as decoded
  std::set<Key> acked_before_close;  // what had been acked when the connection was dropped
  std::set<Key> acked;
  std::vector<Key> order;            // first arrivals, in arrival order
  int total = 0;
  int connections = 0;
  int bad_messages = 0;

 private:
  struct Conn : std::enable_shared_from_this<Conn> {
    explicit Conn(asio::io_context& io) : socket(io) {}
    asio::ip::tcp::socket socket;
    std::array<std::uint8_t, kWireHeaderSize> header{};
    WireHeader h;
    std::vector<std::uint8_t> body;
  };

  void Accept() {
    auto conn = std::make_shared<Conn>(io_);
    acceptor_.async_accept(conn->socket, [this, conn](const asio::error_code& ec) {
      if (ec) return;
      {
        std::lock_guard<std::mutex> lock(mu_);
        ++connections;
      }
      conns_.push_back(conn);
      ReadHeader(conn);
      Accept();
    });
  }

  void ReadHeader(std::shared_ptr<Conn> c) {
    asio::async_read(c->socket, asio::buffer(c->header), [this, c](const asio::error_code& ec, std::size_t) {
      if (ec) return;
      if (ParseHeader(c->header, WireLimits{}, c->h) != WireError::kNone) return Bad(c);
      c->body.resize(c->h.tag_len + c->h.payload_len);
      asio::async_read(c->socket, asio::buffer(c->body), [this, c](const asio::error_code& bec, std::size_t) {
        if (bec) return;
        OnMessage(c);
      });
    });
  }

  // Reads and drops whatever the rig still sends until it closes its side.
  void Discard(std::shared_ptr<Conn> c) {
    c->body.resize(64 * 1024);
    c->socket.async_read_some(asio::buffer(c->body), [this, c](const asio::error_code& ec, std::size_t) {
      if (ec) {
        asio::error_code ignored;
        c->socket.close(ignored);
        return;
      }
      Discard(c);
    });
  }

  void Bad(const std::shared_ptr<Conn>& c) {
    std::lock_guard<std::mutex> lock(mu_);
    ++bad_messages;
    asio::error_code ec;
    c->socket.close(ec);
    cv_.notify_all();
  }

  void OnMessage(const std::shared_ptr<Conn>& c) {
    Message m;
    std::span<const std::uint8_t> all(c->body);
    if (FinishMessage(c->h, all.first(c->h.tag_len), all.subspan(c->h.tag_len), m) !=
        WireError::kNone)
      return Bad(c);
    const Key key{m.session_id(), m.seq()};
    bool ack = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (++received[key] == 1) order.push_back(key);
      ++total;
      stored.emplace(key, m);
      if (total == opt_.close_after) {
        acked_before_close = acked;
        asio::error_code ec;
        if (opt_.abrupt) {
          c->socket.close(ec);
        } else {
          c->socket.shutdown(asio::socket_base::shutdown_send, ec);
          Discard(c);
        }
        cv_.notify_all();
        return;
      }
      ack = !opt_.silent;
      if (ack) acked.insert(key);
      cv_.notify_all();
    }
    if (ack) {
      Message a;
      a.type = MessageType::kAck;
      a.tag = {{"session_id", key.first}, {"seq", key.second}};
      asio::error_code ec;
      asio::write(c->socket, asio::buffer(Encode(a)), ec);  // tiny: a blocking write is fine
      if (ec) return;
    }
    ReadHeader(c);
  }

  Options opt_;
  asio::io_context io_;
  asio::ip::tcp::acceptor acceptor_;
  unsigned short port_ = 0;
  std::vector<std::weak_ptr<Conn>> conns_;
  std::thread thread_;
};

}  // namespace er::test
