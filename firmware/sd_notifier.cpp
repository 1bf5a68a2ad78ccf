#include "firmware/sd_notifier.h"

#include <cstdint>
#include <cstring>

#include "common/log.h"

#ifdef ER_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

namespace er {

SdNotifier::SdNotifier() {
#ifdef ER_HAVE_SYSTEMD
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_ns_ = static_cast<Nanos>(usec) * 1000;
  if (watchdog_ns_ > 0)
    Log("rigd")->info("systemd watchdog: {:.0f} ms; pinging every {:.0f} ms", ToMs(watchdog_ns_),
                      ToMs(watchdog_ns_ / 2));
#endif
}

void SdNotifier::Send(const std::string& state) {
#ifdef ER_HAVE_SYSTEMD
  const int rc = sd_notify(0, state.c_str());
  if (rc < 0) Log("rigd")->warn("sd_notify: {}", std::strerror(-rc));
#else
  (void)state;
#endif
}

void SdNotifier::Ready(const std::string& status) { Send("READY=1\nSTATUS=" + status); }

void SdNotifier::Status(const std::string& status) { Send("STATUS=" + status); }

void SdNotifier::Stopping() { Send("STOPPING=1\nSTATUS=stopping"); }

void SdNotifier::KeepAlive() {
  if (watchdog_ns_ <= 0) return;
  const Nanos now = SystemClock().Now();
  if (last_ping_ != 0 && now - last_ping_ < watchdog_ns_ / 2) return;
  last_ping_ = now;
  Send("WATCHDOG=1");
}

}  // namespace er
