#pragma once
// `etex receive`: a TCP server that takes the rig's messages, stores them with a DatasetWriter
// and acknowledges each one only after it is durably on disk. One rig connection at a time; a
// new connection replaces the current one (a rig that rebooted leaves a dead socket behind).
#include <atomic>
#include <cstdint>
#include <memory>

#include "common/status.h"
#include "common/wire.h"
#include "host/receive/receiver_options.h"

namespace er {

struct ReceiverStats {
  std::uint64_t messages = 0;     // stored or re-acknowledged
  std::uint64_t frames = 0;       // frames newly stored
  std::uint64_t duplicates = 0;   // messages that were already stored (acked again)
  std::uint64_t bytes = 0;        // payload bytes newly stored
  std::uint64_t rejected = 0;     // connections closed for a wire error
  WireError last_rejection = WireError::kNone;  // the decoder's reason for the last of them
  std::uint64_t store_errors = 0; // messages that could not be stored (not acked)
};

class Receiver {
 public:
  explicit Receiver(ReceiverOptions options);
  ~Receiver();
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  // Listens and serves until Stop(), a signal (stop_on_signals), the first session end (once)
  // or the idle timeout. Fails when the options are bad or the address cannot be bound.
  Status Run();
  // From any thread, also before Run().
  void Stop();
  // The port being listened on; 0 until Run() is listening.
  std::uint16_t BoundPort() const { return bound_port_.load(); }
  // A snapshot; safe from any thread.
  ReceiverStats Stats() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<std::uint16_t> bound_port_{0};
};

}  // namespace er
