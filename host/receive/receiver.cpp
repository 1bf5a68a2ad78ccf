#include "host/receive/receiver.h"

#include <chrono>
#include <mutex>
#include <optional>

#include <asio.hpp>

#include "common/atomic_file.h"
#include "common/dataset_writer.h"
#include "common/log.h"
#include "host/receive/connection.h"

namespace er {
using SteadyClock = std::chrono::steady_clock;

class Receiver::Impl {
 public:
  Impl(ReceiverOptions options, std::atomic<std::uint16_t>& bound_port)
      : options_(std::move(options)),
        bound_port_(bound_port),
        writer_(options_.out_dir, options_.writer),
        acceptor_(io_),
        idle_timer_(io_) {}

  Status Run();
  void Stop() {
    stop_requested_ = true;
    asio::post(io_, [this] { Shutdown("stop requested"); });
  }
  ReceiverStats Stats() const {
    std::lock_guard<std::mutex> lock(stats_mu_);
    return stats_;
  }

 private:
  Status Listen();
  void Accept();
  void ArmIdle();
  void Shutdown(const std::string& why);
  Status StoreMessage(const Message& m, StoreOutcome& o);
  void Acked(const StoreOutcome& o);
  void Progress(const StoreOutcome& o);

  ReceiverOptions options_;
  std::atomic<std::uint16_t>& bound_port_;
  DatasetWriter writer_;
  asio::io_context io_;
  asio::ip::tcp::acceptor acceptor_;
  asio::steady_timer idle_timer_;
  std::optional<asio::signal_set> signals_;
  std::shared_ptr<Connection> current_;
  std::atomic<bool> stop_requested_{false};
  bool stopping_ = false;
  SteadyClock::time_point last_message_ = SteadyClock::now();

  mutable std::mutex stats_mu_;
  ReceiverStats stats_;
  std::uint64_t progress_frames_ = 0;
  std::uint64_t progress_bytes_ = 0;
  SteadyClock::time_point progress_since_ = SteadyClock::now();
};

Status Receiver::Impl::Listen() {
  std::string host;
  std::uint16_t port = 0;
  ER_RETURN_IF_ERROR(ParseHostPort(options_.listen, host, port));
  asio::error_code ec;
  asio::ip::tcp::resolver resolver(io_);
  const auto results = resolver.resolve(host, std::to_string(port),
                                        asio::ip::tcp::resolver::passive, ec);
  if (ec || results.empty())
    return {Code::kInvalidArgument,
            "listen address " + options_.listen + ": cannot resolve " + host + ": " + ec.message()};
  const asio::ip::tcp::endpoint ep = results.begin()->endpoint();
  const std::string where = "cannot listen on " + options_.listen + ": ";
  acceptor_.open(ep.protocol(), ec);
  if (!ec) acceptor_.set_option(asio::ip::tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.bind(ep, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return {Code::kIo, where + ec.message()};
  const std::uint16_t bound = acceptor_.local_endpoint(ec).port();
  if (ec) return {Code::kIo, where + ec.message()};
  bound_port_ = bound;
  Log("receive")->info("listening on {}:{}, datasets go to {}", host, bound, options_.out_dir);
  return Status::Ok();
}

Status Receiver::Impl::Run() {
  ER_RETURN_IF_ERROR(options_.Check().Prefixed("receiver options"));
  ER_RETURN_IF_ERROR(MakeDirs(options_.out_dir));
  ER_RETURN_IF_ERROR(Listen());
  if (options_.on_listening) options_.on_listening(bound_port_.load());
  if (options_.stop_on_signals) {
    signals_.emplace(io_, SIGINT, SIGTERM);
    signals_->async_wait([this](const asio::error_code& ec, int sig) {
      if (!ec) Shutdown(sig == SIGINT ? "SIGINT" : "SIGTERM");
    });
  }
  Accept();
  last_message_ = SteadyClock::now();
  ArmIdle();
  if (stop_requested_) Shutdown("stop requested");
  Status result;
  try {
    io_.run();
  } catch (const std::exception& e) {
    // Nothing in the handlers should throw (the writer returns Status); if something does
    // (out of memory), end cleanly with what is stored so far rather than terminate.
    result = Status(Code::kIo, std::string("receiver stopped by an exception: ") + e.what());
    Log("receive")->error("{}", result.message());
  }
  Status flushed = writer_.Flush();
  bound_port_ = 0;
  return result.ok() ? flushed : result;
}

void Receiver::Impl::Accept() {
  acceptor_.async_accept([this](const asio::error_code& ec, asio::ip::tcp::socket socket) {
    if (stopping_) return;
    if (ec) {
      if (ec == asio::error::operation_aborted) return;
      Log("receive")->warn("accept failed: {}", ec.message());
      Accept();
      return;
    }
    if (auto old = current_) old->Close("replaced by a new connection");
    Connection::Hooks hooks;
    hooks.store = [this](const Message& m, StoreOutcome& o) { return StoreMessage(m, o); };
    hooks.acked = [this](const StoreOutcome& o) { Acked(o); };
    hooks.rejected = [this](WireError e) {
      std::lock_guard<std::mutex> lock(stats_mu_);
      stats_.rejected++;
      stats_.last_rejection = e;
    };
    hooks.closed = [this](Connection* c) {
      if (current_.get() == c) current_.reset();
      // Counts in capture.json are refreshed lazily while frames stream; catch up now.
      if (Status s = writer_.Flush(); !s.ok()) Log("receive")->error("{}", s.ToString());
    };
    current_ = std::make_shared<Connection>(std::move(socket), options_.limits, std::move(hooks));
    current_->Start();
    Accept();
  });
}

void Receiver::Impl::ArmIdle() {
  if (options_.idle_timeout_s <= 0 || stopping_) return;
  const auto idle = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(options_.idle_timeout_s));
  idle_timer_.expires_at(last_message_ + idle);
  idle_timer_.async_wait([this, idle](const asio::error_code& ec) {
    if (ec || stopping_) return;
    if (SteadyClock::now() - last_message_ >= idle) {
      Shutdown("no message for " + std::to_string(options_.idle_timeout_s) + " s");
      return;
    }
    ArmIdle();
  });
}

void Receiver::Impl::Shutdown(const std::string& why) {
  if (stopping_) return;
  stopping_ = true;
  Log("receive")->info("stopping: {}", why);
  asio::error_code ec;
  acceptor_.close(ec);
  idle_timer_.cancel();
  if (signals_) signals_->cancel(ec);
  if (auto c = current_) c->Close("receiver stopping");
  current_.reset();
}

Status Receiver::Impl::StoreMessage(const Message& m, StoreOutcome& o) {
  last_message_ = SteadyClock::now();
  Status s = writer_.Store(m, &o);
  std::lock_guard<std::mutex> lock(stats_mu_);
  if (!s.ok()) {
    stats_.store_errors++;
    return s;
  }
  stats_.messages++;
  if (o.duplicate) {
    stats_.duplicates++;
  } else {
    stats_.bytes += o.bytes_written;
    if (o.type == MessageType::kFrame) stats_.frames++;
  }
  return s;
}

void Receiver::Impl::Progress(const StoreOutcome& o) {
  if (o.duplicate || o.type != MessageType::kFrame) return;
  progress_frames_++;
  progress_bytes_ += o.bytes_written;
  if (progress_frames_ < static_cast<std::uint64_t>(options_.progress_every)) return;
  const auto now = SteadyClock::now();
  const double dt = std::max(1e-6, std::chrono::duration<double>(now - progress_since_).count());
  std::uint64_t total = 0;
  {
    std::lock_guard<std::mutex> lock(stats_mu_);
    total = stats_.frames;
  }
  Log("receive")->info("{} frames stored (session {}): {:.1f} frames/s, {:.1f} MB/s", total,
                       o.session_id, progress_frames_ / dt, progress_bytes_ / dt / 1e6);
  progress_frames_ = 0;
  progress_bytes_ = 0;
  progress_since_ = now;
}

void Receiver::Impl::Acked(const StoreOutcome& o) {
  Progress(o);
  if (!o.session_ended) return;
  if (Status s = writer_.Flush(); !s.ok()) Log("receive")->error("{}", s.ToString());
  if (options_.on_session_end) options_.on_session_end({o.session_id, o.session_dir, o.duplicate});
  if (options_.once) Shutdown("--once: session " + o.session_id + " ended");
}

Receiver::Receiver(ReceiverOptions options)
    : impl_(std::make_unique<Impl>(std::move(options), bound_port_)) {}
Receiver::~Receiver() = default;
Status Receiver::Run() { return impl_->Run(); }
void Receiver::Stop() { impl_->Stop(); }
ReceiverStats Receiver::Stats() const { return impl_->Stats(); }

}  // namespace er
