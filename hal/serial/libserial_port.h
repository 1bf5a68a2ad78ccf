#pragma once
// hal::SerialPort over libserial (LibSerial::SerialPort, Debian libserial-dev 1.0). libserial
// throws; this adapter catches at every call and returns Statuses naming the port.
#include <memory>
#include <mutex>
#include <string>

#include "common/status.h"
#include "hal/serial_port.h"

namespace LibSerial {
class SerialPort;
}

namespace er::hal {

struct SerialPortOptions {
  int baud = 115200;                 // one of the standard termios rates (see SupportedBaud)
  int character_size = 8;            // data bits, 5..8
  std::string parity = "none";       // "none" | "even" | "odd"
  int stop_bits = 1;                 // 1 | 2
  std::string flow_control = "none";  // "none" | "hardware" (RTS/CTS) | "software" (XON/XOFF)
  double dtr_pulse_ms = 100.0;       // Reset(): how long DTR is held low (resets Arduino boards)
  Status Check() const;
};

// True when libserial has a BaudRate for this rate.
bool SupportedBaud(int baud);

class LibSerialPort final : public SerialPort {
 public:
  // Opens `path` (a tty, or a pseudo-terminal's slave) with the options applied.
  static Status Open(const std::string& path, const SerialPortOptions& options,
                     std::unique_ptr<LibSerialPort>& out);
  ~LibSerialPort() override;

  // Safe to call from another thread while one thread reads (Halt writes so).
  Status Write(const std::string& bytes) override;
  // Lines end at '\n'; a trailing '\r' is dropped. A line cut by the timeout is kept and
  // completed by the next call, so no bytes are lost to timeouts.
  Status ReadLine(std::string& line, Nanos timeout) override;
  Status Flush() override;
  // Pulses DTR low for dtr_pulse_ms; kUnsupported when the port has no modem lines (a pty).
  Status Reset() override;
  std::string Name() const override { return path_; }

 private:
  LibSerialPort(std::string path, SerialPortOptions options);
  std::string path_;
  SerialPortOptions options_;
  std::unique_ptr<LibSerial::SerialPort> port_;
  std::mutex write_mu_;
  std::string pending_;  // bytes read after the last complete line
};

}  // namespace er::hal
