#pragma once
// The uplink: one thread that streams the spool to the host over TCP (protocol.md). It sends
// pending messages in spool order with up to `window` unacknowledged, deletes each file when its
// ack arrives, and on a disconnect, a protocol error or a silent peer (no ack for
// ack_timeout_ms) drops the connection, waits (reconnect_ms doubling up to 8x) and resends every
// unacknowledged message in order. It never blocks the caller: Notify() only wakes the thread.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/rig_config.h"
#include "common/status.h"
#include "firmware/spool.h"

namespace er {

struct UplinkOptions {
  std::string host = "127.0.0.1";   // the host running `etex receive`
  int port = 7700;                   // its TCP port
  int window = 16;                   // messages in flight before waiting for acks
  double reconnect_ms = 500.0;       // first retry delay; doubles up to 8x, reset by an ack
  double ack_timeout_ms = 10000.0;   // no ack for this long while messages are in flight: resend
  double connect_timeout_ms = 5000.0;  // a connect attempt that takes longer fails

  static UplinkOptions FromConfig(const UplinkConfig& c);
  Status Check() const;
};

struct UplinkStats {
  std::uint64_t connects = 0;        // successful connections
  std::uint64_t disconnects = 0;     // connections dropped (by the peer, an error or a timeout)
  std::uint64_t sent = 0;            // messages written (resends included)
  std::uint64_t acked = 0;           // acks that removed a spool file
};

class Uplink {
 public:
  Uplink(Spool& spool, UplinkOptions options);
  ~Uplink();  // Stop()s
  Uplink(const Uplink&) = delete;
  Uplink& operator=(const Uplink&) = delete;

  // Starts the thread; it connects at once and sends whatever the spool holds.
  Status Start();
  // New messages were spooled: send them. Cheap, never blocks; safe from any thread.
  void Notify();
  // Waits until the spool is empty (everything acknowledged) or the timeout passes (real time).
  bool WaitDrained(double timeout_ms);
  // Closes the connection and joins the thread. Unacknowledged messages stay in the spool.
  void Stop();

  bool connected() const { return connected_.load(); }
  UplinkStats stats() const;

 private:
  class Impl;
  Spool& spool_;
  UplinkOptions options_;
  std::unique_ptr<Impl> impl_;
  std::thread thread_;
  std::atomic<bool> connected_{false};
  mutable std::mutex mu_;             // guards stats_ and drained_cv_
  std::condition_variable drained_cv_;
  UplinkStats stats_;
  friend class Impl;
};

}  // namespace er
