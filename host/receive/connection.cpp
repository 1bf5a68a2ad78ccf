#include "host/receive/connection.h"

#include "common/log.h"

namespace er {

Connection::Connection(asio::ip::tcp::socket socket, WireLimits limits, Hooks hooks)
    : socket_(std::move(socket)), limits_(limits), hooks_(std::move(hooks)) {
  asio::error_code ec;
  const auto ep = socket_.remote_endpoint(ec);
  peer_ = ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
  socket_.set_option(asio::ip::tcp::no_delay(true), ec);  // acks are tiny and latency-bound
}

void Connection::Start() {
  Log("receive")->info("{}: connected", peer_);
  ReadHeader();
}

void Connection::Close(const std::string& why) {
  if (closed_) return;
  closed_ = true;
  Log("receive")->info("{}: connection closed ({})", peer_, why);
  asio::error_code ec;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  socket_.close(ec);
  if (hooks_.closed) hooks_.closed(this);
}

void Connection::Reject(WireError e, const std::string& detail) {
  Log("receive")->warn("{}: rejected a message: {}{}; closing the connection", peer_,
                       WireErrorName(e), detail);
  if (hooks_.rejected) hooks_.rejected(e);
  Close(std::string("rejected: ") + WireErrorName(e));
}

void Connection::ReadHeader() {
  if (closed_) return;
  asio::async_read(socket_, asio::buffer(header_bytes_),
                   [self = shared_from_this()](const asio::error_code& ec, std::size_t n) {
                     self->OnHeader(ec, n);
                   });
}

void Connection::OnHeader(const asio::error_code& ec, std::size_t n) {
  if (closed_) return;
  if (ec) {
    if (n == 0 && (ec == asio::error::eof || ec == asio::error::connection_reset))
      Close("peer closed the connection");
    else if (n > 0)
      Reject(WireError::kTruncated, " (" + std::to_string(n) + " of " +
                                        std::to_string(kWireHeaderSize) + " header bytes)");
    else
      Close(ec.message());
    return;
  }
  // Nothing is allocated from the announced lengths before ParseHeader has checked them.
  const WireError e = ParseHeader(header_bytes_, limits_, header_);
  if (e != WireError::kNone) {
    Reject(e, "");
    return;
  }
  body_.resize(static_cast<std::size_t>(header_.tag_len) +
               static_cast<std::size_t>(header_.payload_len));
  asio::async_read(socket_, asio::buffer(body_),
                   [self = shared_from_this()](const asio::error_code& ec2, std::size_t n2) {
                     self->OnBody(ec2, n2);
                   });
}

void Connection::OnBody(const asio::error_code& ec, std::size_t n) {
  if (closed_) return;
  if (ec) {
    if (ec == asio::error::operation_aborted) return;
    Reject(WireError::kTruncated, " (" + std::to_string(n) + " of " +
                                      std::to_string(body_.size()) + " bytes after the header: " +
                                      ec.message() + ")");
    return;
  }
  const std::span<const std::uint8_t> body(body_);
  Message m;
  const WireError e = FinishMessage(header_, body.first(header_.tag_len),
                                    body.subspan(header_.tag_len), m);
  if (e != WireError::kNone) {
    Reject(e, "");
    return;
  }
  StoreOutcome outcome;
  const Status s = hooks_.store(m, outcome);
  if (!s.ok()) {
    Log("receive")->error("{}: not stored, not acknowledged: {}", peer_, s.ToString());
    Close("store failed");
    return;
  }
  ack_ = EncodePrefix(MessageType::kAck,
                      nlohmann::json{{"session_id", m.session_id()}, {"seq", m.seq()}}.dump(), {});
  asio::async_write(socket_, asio::buffer(ack_),
                    [self = shared_from_this(), outcome](const asio::error_code& ec2,
                                                         std::size_t) {
                      if (self->closed_) return;
                      if (ec2) {
                        self->Close("ack not sent: " + ec2.message());
                        return;
                      }
                      if (self->hooks_.acked) self->hooks_.acked(outcome);
                      self->ReadHeader();
                    });
}

}  // namespace er
