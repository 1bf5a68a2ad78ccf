#pragma once
// One rig connection: header -> checks -> tag and payload -> store -> ack, one message at a
// time. Any wire error closes the connection (the rig reconnects and resends what is unacked).
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <asio.hpp>

#include "common/dataset_writer.h"
#include "common/status.h"
#include "common/wire.h"

namespace er {

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  struct Hooks {
    // Stores a message durably; ok means it may be acknowledged.
    std::function<Status(const Message&, StoreOutcome&)> store;
    // After the ack of a stored message went out.
    std::function<void(const StoreOutcome&)> acked;
    // A message was rejected by the decoder (the connection is being closed).
    std::function<void(WireError)> rejected;
    // The connection is closed; called once.
    std::function<void(Connection*)> closed;
  };

  Connection(asio::ip::tcp::socket socket, WireLimits limits, Hooks hooks);
  void Start();
  // Idempotent; pending reads and writes end with operation_aborted.
  void Close(const std::string& why);
  const std::string& peer() const { return peer_; }

 private:
  void ReadHeader();
  void OnHeader(const asio::error_code& ec, std::size_t n);
  void OnBody(const asio::error_code& ec, std::size_t n);
  void Reject(WireError e, const std::string& detail);

  asio::ip::tcp::socket socket_;
  WireLimits limits_;
  Hooks hooks_;
  std::string peer_;
  std::array<std::uint8_t, kWireHeaderSize> header_bytes_{};
  WireHeader header_;
  std::vector<std::uint8_t> body_;
  std::vector<std::uint8_t> ack_;
  bool closed_ = false;
};

}  // namespace er
