#pragma once
// A message-aware TCP proxy for tests: forwards rig -> host traffic message by message and
// host -> rig bytes as they come; on its first connection it closes both sockets after a given
// number of frames, as a cable pulled mid-stream would. Later connections pass everything.
#include <asio.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/wire.h"

namespace er::test {

class DropProxy {
 public:
  DropProxy(std::uint16_t upstream_port, int drop_after_frames)
      : acceptor_(io_, asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0)),
        upstream_port_(upstream_port),
        drop_after_(drop_after_frames) {
    thread_ = std::thread([this] { AcceptLoop(); });
  }
  ~DropProxy() {
    stop_ = true;
    // A blocking accept() is not woken by close() from another thread: connect once to wake it.
    asio::error_code ec;
    Socket wake(io_);
    wake.connect({asio::ip::make_address("127.0.0.1"), port()}, ec);
    if (thread_.joinable()) thread_.join();
    acceptor_.close(ec);
    for (auto& t : pumps_)
      if (t.joinable()) t.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  int connections() const { return connections_.load(); }
  bool dropped() const { return dropped_.load(); }

 private:
  using Socket = asio::ip::tcp::socket;

  void AcceptLoop() {
    while (!stop_) {
      auto client = std::make_shared<Socket>(io_);
      asio::error_code ec;
      acceptor_.accept(*client, ec);
      if (ec || stop_) return;
      auto server = std::make_shared<Socket>(io_);
      server->connect({asio::ip::make_address("127.0.0.1"), upstream_port_}, ec);
      if (ec) continue;
      const bool first = connections_.fetch_add(1) == 0;
      pumps_.emplace_back([this, client, server, first] { RigToHost(client, server, first); });
      pumps_.emplace_back([client, server] { HostToRig(server, client); });
    }
  }

  void RigToHost(std::shared_ptr<Socket> from, std::shared_ptr<Socket> to, bool may_drop) {
    int frames = 0;
    asio::error_code ec;
    std::vector<std::uint8_t> header(kWireHeaderSize), body;
    while (true) {
      asio::read(*from, asio::buffer(header), ec);
      if (ec) break;
      WireHeader h;
      if (ParseHeader(header, WireLimits{}, h) != WireError::kNone) break;
      body.resize(h.tag_len + h.payload_len);
      asio::read(*from, asio::buffer(body), ec);
      if (ec) break;
      asio::write(*to, asio::buffer(header), ec);
      if (!ec) asio::write(*to, asio::buffer(body), ec);
      if (ec) break;
      if (h.type == MessageType::kFrame && may_drop && ++frames == drop_after_) {
        dropped_ = true;
        break;
      }
    }
    from->close(ec);
    to->close(ec);
  }

  static void HostToRig(std::shared_ptr<Socket> from, std::shared_ptr<Socket> to) {
    std::vector<std::uint8_t> buf(64 * 1024);
    asio::error_code ec;
    while (true) {
      const std::size_t n = from->read_some(asio::buffer(buf), ec);
      if (ec) break;
      asio::write(*to, asio::buffer(buf.data(), n), ec);
      if (ec) break;
    }
    from->close(ec);
    to->close(ec);
  }

  asio::io_context io_;
  asio::ip::tcp::acceptor acceptor_;
  std::uint16_t upstream_port_;
  int drop_after_;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  std::atomic<bool> dropped_{false};
  std::thread thread_;
  std::vector<std::thread> pumps_;
};

}  // namespace er::test
