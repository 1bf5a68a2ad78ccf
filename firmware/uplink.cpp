#include "firmware/uplink.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <set>
#include <utility>

#include <asio.hpp>

#include "common/log.h"
#include "common/wire.h"

namespace er {
namespace {

auto& L() {
  static auto log = Log("uplink");
  return log;
}

std::chrono::milliseconds MsDuration(double ms) {
  return std::chrono::milliseconds(static_cast<long long>(std::max(1.0, ms)));
}

// Acks are tiny; anything bigger from the host is a protocol error, not something to buffer.
WireLimits AckLimits() {
  WireLimits l;
  l.max_tag_bytes = 64 * 1024;
  l.max_payload_bytes = 64 * 1024;
  return l;
}

using Key = std::pair<std::string, std::uint64_t>;

}  // namespace

UplinkOptions UplinkOptions::FromConfig(const UplinkConfig& c) {
  UplinkOptions o;
  o.host = c.host;
  o.port = c.port;
  o.window = c.window;
  o.reconnect_ms = c.reconnect_ms;
  o.ack_timeout_ms = c.ack_timeout_ms;
  return o;
}

Status UplinkOptions::Check() const {
  if (host.empty()) return {Code::kInvalidArgument, "uplink.host: empty"};
  // One colon is HOST:PORT, which would resolve as a name and fail for ever; two or more is an
  // IPv6 address ("::1"), which asio takes bare.
  if (std::count(host.begin(), host.end(), ':') == 1 || host.find_first_of("[]/ ") != std::string::npos)
    return {Code::kInvalidArgument, "uplink.host: \"" + host +
                                        "\" is not a host name or address (give the port on its "
                                        "own: uplink.port, rigd --port)"};
  if (port < 1 || port > 65535)
    return {Code::kInvalidArgument, "uplink.port: expected 1..65535, got " + std::to_string(port)};
  if (window < 1) return {Code::kInvalidArgument, "uplink.window: expected >= 1"};
  if (!(reconnect_ms > 0)) return {Code::kInvalidArgument, "uplink.reconnect_ms: expected > 0"};
  if (!(ack_timeout_ms > 0))
    return {Code::kInvalidArgument, "uplink.ack_timeout_ms: expected > 0"};
  if (!(connect_timeout_ms > 0))
    return {Code::kInvalidArgument, "uplink.connect_timeout_ms: expected > 0"};
  return Status::Ok();
}

// Everything runs on one io_context in the uplink thread, so the members below need no lock.
// Every asynchronous handler carries the generation it was started in; a handler from a closed
// connection sees a newer generation and does nothing.
class Uplink::Impl {
 public:
  explicit Impl(Uplink& up)
      : up_(up),
        opt_(up.options_),
        socket_(io_),
        resolver_(io_),
        retry_timer_(io_),
        connect_timer_(io_),
        ack_timer_(io_),
        work_(asio::make_work_guard(io_)),
        backoff_ms_(opt_.reconnect_ms) {}

  void Run() {
    asio::post(io_, [this] { Connect(); });
    io_.run();
  }

  void Notify() {
    asio::post(io_, [this] {
      dirty_ = true;
      Pump();
    });
  }

  void Stop() {
    asio::post(io_, [this] {
      stopping_ = true;
      Close("");
      retry_timer_.cancel();
      work_.reset();
      io_.stop();
    });
  }

 private:
  std::string Peer() const { return opt_.host + ":" + std::to_string(opt_.port); }

  void Connect() {
    if (stopping_) return;
    const std::uint64_t gen = ++gen_;
    resolver_.async_resolve(
        opt_.host, std::to_string(opt_.port),
        [this, gen](const asio::error_code& ec, asio::ip::tcp::resolver::results_type results) {
          if (gen != gen_) return;
          if (ec) return ConnectFailed("resolve: " + ec.message());
          connect_timer_.expires_after(MsDuration(opt_.connect_timeout_ms));
          connect_timer_.async_wait([this, gen](const asio::error_code& tec) {
            if (tec || gen != gen_ || up_.connected_) return;
            asio::error_code ignored;
            socket_.close(ignored);  // fails the pending connect with operation_aborted
          });
          asio::async_connect(socket_, results,
                              [this, gen](const asio::error_code& cec, const auto&) {
                                if (gen != gen_) return;
                                connect_timer_.cancel();
                                if (cec) return ConnectFailed(cec.message());
                                OnConnected();
                              });
        });
  }

  void ConnectFailed(const std::string& why) {
    asio::error_code ignored;
    socket_.close(ignored);
    // Warn once per outage; the retries after it are debug noise.
    if (!outage_logged_) {
      L()->warn("cannot connect to {}: {}; retrying (frames stay in the spool)", Peer(), why);
      outage_logged_ = true;
    } else {
      L()->debug("connect to {} failed: {}", Peer(), why);
    }
    ScheduleReconnect();
  }

  void ScheduleReconnect() {
    if (stopping_) return;
    const double delay = backoff_ms_;
    backoff_ms_ = std::min(backoff_ms_ * 2, opt_.reconnect_ms * 8);
    retry_timer_.expires_after(MsDuration(delay));
    retry_timer_.async_wait([this](const asio::error_code& ec) {
      if (!ec) Connect();
    });
  }

  void OnConnected() {
    asio::error_code ignored;
    socket_.set_option(asio::ip::tcp::no_delay(true), ignored);
    socket_.set_option(asio::socket_base::keep_alive(true), ignored);
    up_.connected_ = true;
    outage_logged_ = false;
    {
      std::lock_guard<std::mutex> lock(up_.mu_);
      ++up_.stats_.connects;
    }
    const std::size_t pending = up_.spool_.PendingCount();
    L()->info("connected to {}; {} message(s) to send", Peer(), pending);
    in_flight_.clear();
    queue_.clear();
    dirty_ = true;  // everything unacknowledged goes again, in spool order
    ReadHeader(gen_);
    Pump();
  }

  void Close(const std::string& why) {
    ++gen_;
    asio::error_code ignored;
    socket_.close(ignored);
    resolver_.cancel();
    connect_timer_.cancel();
    ack_timer_.cancel();
    writing_ = false;
    const std::size_t unacked = in_flight_.size();
    in_flight_.clear();
    queue_.clear();
    if (up_.connected_.exchange(false)) {
      if (why.empty()) {  // our own Stop(): not a drop
        L()->info("closed the connection to {}; {} message(s) stay in the spool", Peer(),
                  up_.spool_.PendingCount());
        return;
      }
      {
        std::lock_guard<std::mutex> lock(up_.mu_);
        ++up_.stats_.disconnects;
      }
      L()->warn("disconnected from {}: {}; {} message(s) unacknowledged will be resent", Peer(),
                why, unacked);
    }
  }

  void Drop(const std::string& why) {
    Close(why);
    ScheduleReconnect();
  }

  void ReadHeader(std::uint64_t gen) {
    asio::async_read(socket_, asio::buffer(header_),
                     [this, gen](const asio::error_code& ec, std::size_t) {
                       if (gen != gen_) return;
                       if (ec) {
                         return Drop(ec == asio::error::eof ? "closed by the host"
                                                            : ec.message());
                       }
                       WireError we = ParseHeader(header_, AckLimits(), hdr_);
                       if (we != WireError::kNone)
                         return Drop(std::string("bad message from host: ") + WireErrorName(we));
                       body_.resize(static_cast<std::size_t>(hdr_.tag_len + hdr_.payload_len));
                       if (body_.empty()) return OnBody(gen);
                       asio::async_read(socket_, asio::buffer(body_),
                                        [this, gen](const asio::error_code& bec, std::size_t) {
                                          if (gen != gen_) return;
                                          if (bec) return Drop(bec.message());
                                          OnBody(gen);
                                        });
                     });
  }

  void OnBody(std::uint64_t gen) {
    Message m;
    std::span<const std::uint8_t> all(body_);
    WireError we = FinishMessage(hdr_, all.first(hdr_.tag_len), all.subspan(hdr_.tag_len), m);
    if (we != WireError::kNone)
      return Drop(std::string("bad message from host: ") + WireErrorName(we));
    if (m.type != MessageType::kAck) {
      L()->warn("ignoring a {} message from the host", MessageTypeName(m.type));
    } else {
      OnAck(m.session_id(), m.seq());
    }
    if (gen == gen_) ReadHeader(gen);
  }

  void OnAck(const std::string& session, std::uint64_t seq) {
    in_flight_.erase({session, seq});
    Status s = up_.spool_.Ack(session, seq);
    if (s.ok()) {
      backoff_ms_ = opt_.reconnect_ms;  // the link works: the next outage starts from scratch
      {
        std::lock_guard<std::mutex> lock(up_.mu_);
        ++up_.stats_.acked;
      }
      up_.drained_cv_.notify_all();
    } else if (s.code() == Code::kNotFound) {
      L()->debug("ack for {}/{}: already removed", session, seq);
    } else {
      L()->error("ack for {}/{}: {}", session, seq, s.ToString());
    }
    if (in_flight_.empty())
      ack_timer_.cancel();
    else
      ArmAckTimer();  // progress: the silence clock starts again
    Pump();
  }

  void ArmAckTimer() {
    const std::uint64_t gen = gen_;
    ack_timer_.expires_after(MsDuration(opt_.ack_timeout_ms));
    ack_timer_.async_wait([this, gen](const asio::error_code& ec) {
      if (ec || gen != gen_) return;
      Drop("no ack for " + std::to_string(static_cast<long long>(opt_.ack_timeout_ms)) + " ms");
    });
  }

  // The next spooled message not yet sent on this connection, in spool order.
  bool NextToSend(SpoolEntry& out) {
    if (queue_.empty() && dirty_) {
      dirty_ = false;
      for (auto& e : up_.spool_.Pending())
        if (!in_flight_.count({e.session_id, e.seq})) queue_.push_back(std::move(e));
    }
    if (queue_.empty()) return false;
    out = std::move(queue_.front());
    queue_.pop_front();
    return true;
  }

  void Pump() {
    if (!up_.connected_ || writing_ || stopping_) return;
    while (static_cast<int>(in_flight_.size()) < opt_.window) {
      SpoolEntry e;
      if (!NextToSend(e)) return;
      std::vector<std::uint8_t> bytes;
      Status s = up_.spool_.Read(e, bytes, nullptr);
      if (!s.ok()) {
        if (s.code() != Code::kNotFound) L()->error("not sent: {}", s.ToString());
        continue;  // corrupt files are quarantined by Read; the rest is retried on a refill
      }
      const bool was_idle = in_flight_.empty();
      in_flight_.insert({e.session_id, e.seq});
      if (was_idle) ArmAckTimer();
      write_buf_ = std::move(bytes);
      writing_ = true;
      const std::uint64_t gen = gen_;
      asio::async_write(socket_, asio::buffer(write_buf_),
                        [this, gen](const asio::error_code& ec, std::size_t) {
                          if (gen != gen_) return;
                          writing_ = false;
                          if (ec) return Drop(ec.message());
                          {
                            std::lock_guard<std::mutex> lock(up_.mu_);
                            ++up_.stats_.sent;
                          }
                          Pump();
                        });
      return;  // one write at a time; its handler pumps the next
    }
  }

  Uplink& up_;
  const UplinkOptions opt_;
  asio::io_context io_;
  asio::ip::tcp::socket socket_;
  asio::ip::tcp::resolver resolver_;
  asio::steady_timer retry_timer_;
  asio::steady_timer connect_timer_;
  asio::steady_timer ack_timer_;
  asio::executor_work_guard<asio::io_context::executor_type> work_;
  double backoff_ms_;
  std::uint64_t gen_ = 0;
  bool stopping_ = false;
  bool writing_ = false;
  bool dirty_ = true;
  bool outage_logged_ = false;
  std::set<Key> in_flight_;         // sent on this connection, not yet acknowledged
  std::deque<SpoolEntry> queue_;    // pending, not yet sent on this connection
  std::vector<std::uint8_t> write_buf_;
  std::array<std::uint8_t, kWireHeaderSize> header_{};
  WireHeader hdr_;
  std::vector<std::uint8_t> body_;
};

Uplink::Uplink(Spool& spool, UplinkOptions options) : spool_(spool), options_(std::move(options)) {}

Uplink::~Uplink() { Stop(); }

Status Uplink::Start() {
  ER_RETURN_IF_ERROR(options_.Check());
  if (thread_.joinable()) return {Code::kInvalidArgument, "uplink: already started"};
  impl_ = std::make_unique<Impl>(*this);
  thread_ = std::thread([this] { impl_->Run(); });
  return Status::Ok();
}

void Uplink::Notify() {
  if (impl_) impl_->Notify();
}

bool Uplink::WaitDrained(double timeout_ms) {
  std::unique_lock<std::mutex> lock(mu_);
  return drained_cv_.wait_for(lock, std::chrono::microseconds(static_cast<long long>(timeout_ms * 1e3)),
                              [this] { return spool_.PendingCount() == 0; });
}

void Uplink::Stop() {
  if (!thread_.joinable()) return;
  impl_->Stop();
  thread_.join();
  impl_.reset();
}

UplinkStats Uplink::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace er
