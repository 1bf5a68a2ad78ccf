#pragma once
// systemd's service protocol for rigd (Type=notify): READY=1 once the devices are open, STATUS=
// lines as scans start and end, WATCHDOG=1 from the event loop, STOPPING=1 on a stop signal.
// Through libsystemd's sd_notify; every call is a no-op when NOTIFY_SOCKET is unset (rigd was
// not started by systemd), so rigd never asks whether it runs under systemd.
#include <string>

#include "common/clock.h"

namespace er {

class SdNotifier {
 public:
  // Reads WATCHDOG_USEC (through sd_watchdog_enabled) once.
  SdNotifier();

  void Ready(const std::string& status);
  void Status(const std::string& status);
  void Stopping();
  // WATCHDOG=1 when half the watchdog interval has passed since the last one; call it from the
  // event loop, so a hung loop stops the pings and systemd restarts rigd.
  void KeepAlive();
  Nanos watchdog_interval() const { return watchdog_ns_; }

 private:
  void Send(const std::string& state);
  Nanos watchdog_ns_ = 0;  // 0: no watchdog
  Nanos last_ping_ = 0;
};

}  // namespace er
