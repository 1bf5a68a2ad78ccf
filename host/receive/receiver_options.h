#pragma once
// What `etex receive` (and `etex demo`, and tests) configure on a Receiver.
#include <cstdint>
#include <functional>
#include <string>

#include "common/dataset_writer.h"
#include "common/status.h"
#include "common/wire.h"

namespace er {

struct SessionEndEvent {
  std::string session_id;
  std::string session_dir;  // <out_dir>/<session_id>
  bool duplicate = false;   // the end was stored by an earlier run and only acknowledged again
};

struct ReceiverOptions {
  std::string listen = "0.0.0.0:7700";  // HOST:PORT to listen on ("[::1]:7700" for IPv6); port 0
                                        // picks a free port (see on_listening / BoundPort)
  std::string out_dir = "out";          // dataset root: one capture folder per session below it
  bool once = false;                    // stop after the first session end is stored and acked
  double idle_timeout_s = 0;            // stop when no message arrived for this long; 0: never
  int progress_every = 20;              // a progress log line every this many frames
  bool stop_on_signals = false;         // SIGINT / SIGTERM stop Run() cleanly (etex receive)
  WireLimits limits;                    // the largest tag and payload a peer may announce
  DatasetWriterOptions writer;          // how the dataset is written
  // Called from Run()'s thread once the socket listens, with the bound port.
  std::function<void(std::uint16_t port)> on_listening;
  // Called from Run()'s thread after a session end was stored and its ack sent.
  std::function<void(const SessionEndEvent&)> on_session_end;

  Status Check() const;
};

// "HOST:PORT" or "[IPv6]:PORT"; the port may be 0.
Status ParseHostPort(const std::string& text, std::string& host, std::uint16_t& port);

}  // namespace er
