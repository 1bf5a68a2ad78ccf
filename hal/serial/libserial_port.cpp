#include "hal/serial/libserial_port.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <utility>

#include <libserial/SerialPort.h>

namespace er::hal {
namespace {

using LibSerial::BaudRate;

bool ToBaud(int baud, BaudRate& out) {
  static const std::pair<int, BaudRate> kRates[] = {
      {1200, BaudRate::BAUD_1200},     {2400, BaudRate::BAUD_2400},
      {4800, BaudRate::BAUD_4800},     {9600, BaudRate::BAUD_9600},
      {19200, BaudRate::BAUD_19200},   {38400, BaudRate::BAUD_38400},
      {57600, BaudRate::BAUD_57600},   {115200, BaudRate::BAUD_115200},
      {230400, BaudRate::BAUD_230400}, {460800, BaudRate::BAUD_460800},
      {500000, BaudRate::BAUD_500000}, {921600, BaudRate::BAUD_921600},
      {1000000, BaudRate::BAUD_1000000}, {1500000, BaudRate::BAUD_1500000},
  };
  for (const auto& [rate, value] : kRates) {
    if (rate == baud) {
      out = value;
      return true;
    }
  }
  return false;
}

LibSerial::CharacterSize ToCharSize(int bits) {
  switch (bits) {
    case 5: return LibSerial::CharacterSize::CHAR_SIZE_5;
    case 6: return LibSerial::CharacterSize::CHAR_SIZE_6;
    case 7: return LibSerial::CharacterSize::CHAR_SIZE_7;
    default: return LibSerial::CharacterSize::CHAR_SIZE_8;
  }
}

LibSerial::Parity ToParity(const std::string& p) {
  if (p == "even") return LibSerial::Parity::PARITY_EVEN;
  if (p == "odd") return LibSerial::Parity::PARITY_ODD;
  return LibSerial::Parity::PARITY_NONE;
}

LibSerial::FlowControl ToFlow(const std::string& f) {
  if (f == "hardware") return LibSerial::FlowControl::FLOW_CONTROL_HARDWARE;
  if (f == "software") return LibSerial::FlowControl::FLOW_CONTROL_SOFTWARE;
  return LibSerial::FlowControl::FLOW_CONTROL_NONE;
}

// libserial's exceptions become Statuses here and nowhere else.
template <class Fn>
Status Guard(const std::string& what, Fn&& fn) {
  try {
    return fn();
  } catch (const LibSerial::ReadTimeout&) {
    return {Code::kTimeout, what + ": timed out"};
  } catch (const LibSerial::OpenFailed& e) {
    return {Code::kNotFound, what + ": cannot open: " + e.what()};
  } catch (const std::exception& e) {
    return {Code::kIo, what + ": " + e.what()};
  }
}

}  // namespace

bool SupportedBaud(int baud) {
  BaudRate b;
  return ToBaud(baud, b);
}

Status SerialPortOptions::Check() const {
  if (!SupportedBaud(baud))
    return {Code::kInvalidArgument, "baud " + std::to_string(baud) + " is not a standard rate"};
  if (character_size < 5 || character_size > 8)
    return {Code::kInvalidArgument, "character_size must be 5..8"};
  if (parity != "none" && parity != "even" && parity != "odd")
    return {Code::kInvalidArgument, "parity must be none, even or odd"};
  if (stop_bits != 1 && stop_bits != 2) return {Code::kInvalidArgument, "stop_bits must be 1 or 2"};
  if (flow_control != "none" && flow_control != "hardware" && flow_control != "software")
    return {Code::kInvalidArgument, "flow_control must be none, hardware or software"};
  if (!(dtr_pulse_ms >= 0)) return {Code::kInvalidArgument, "dtr_pulse_ms must be >= 0"};
  return Status::Ok();
}

LibSerialPort::LibSerialPort(std::string path, SerialPortOptions options)
    : path_(std::move(path)),
      options_(std::move(options)),
      port_(std::make_unique<LibSerial::SerialPort>()) {}

LibSerialPort::~LibSerialPort() {
  try {
    if (port_->IsOpen()) port_->Close();
  } catch (...) {
    // Close() restores the old termios first and throws when the tty is gone (a pty whose
    // master closed, a USB adapter unplugged), leaving itself "open"; libserial's own destructor
    // would then throw again and terminate. Close the descriptor here and let the object go.
    ::close(port_->GetFileDescriptor());
    (void)port_.release();  // deliberate: a few bytes, only on this path
  }
}

Status LibSerialPort::Open(const std::string& path, const SerialPortOptions& options,
                           std::unique_ptr<LibSerialPort>& out) {
  ER_RETURN_IF_ERROR(options.Check().Prefixed(path));
  std::unique_ptr<LibSerialPort> port(new LibSerialPort(path, options));
  ER_RETURN_IF_ERROR(Guard(path, [&] {
    BaudRate baud{};
    ToBaud(options.baud, baud);
    LibSerial::SerialPort& p = *port->port_;
    p.Open(path);
    p.SetBaudRate(baud);
    p.SetCharacterSize(ToCharSize(options.character_size));
    p.SetParity(ToParity(options.parity));
    p.SetStopBits(options.stop_bits == 2 ? LibSerial::StopBits::STOP_BITS_2
                                         : LibSerial::StopBits::STOP_BITS_1);
    p.SetFlowControl(ToFlow(options.flow_control));
    return Status::Ok();
  }));
  out = std::move(port);
  return Status::Ok();
}

Status LibSerialPort::Write(const std::string& bytes) {
  std::lock_guard<std::mutex> lock(write_mu_);
  return Guard(path_ + " write", [&] {
    port_->Write(bytes);
    return Status::Ok();
  });
}

Status LibSerialPort::ReadLine(std::string& line, Nanos timeout) {
  // We wait with poll() ourselves and hand libserial only bytes already there: libserial 1.0's
  // ReadLine(…, ms) passes a remaining time of 0 — "wait forever" — to ReadByte when its deadline
  // falls exactly on a byte, and then hangs on a quiet line.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(timeout);
  for (;;) {
    const std::size_t nl = pending_.find('\n');
    if (nl != std::string::npos) {
      line = pending_.substr(0, nl);
      pending_.erase(0, nl + 1);
      while (!line.empty() && line.back() == '\r') line.pop_back();
      return Status::Ok();
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() < 0) return {Code::kTimeout, path_ + ": no line within the timeout"};
    pollfd p{port_->GetFileDescriptor(), POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0 && errno != EINTR) return {Code::kIo, path_ + " poll: " + std::strerror(errno)};
    if (r <= 0) continue;
    if (p.revents & (POLLERR | POLLHUP | POLLNVAL))
      return {Code::kIo, path_ + ": the port hung up"};
    ER_RETURN_IF_ERROR(Guard(path_ + " read", [&] {
      const int n = port_->GetNumberOfBytesAvailable();
      std::string chunk;
      if (n > 0) port_->Read(chunk, static_cast<std::size_t>(n), 1);
      pending_ += chunk;
      return Status::Ok();
    }));
  }
}

Status LibSerialPort::Flush() {
  pending_.clear();
  return Guard(path_ + " flush", [&] {
    port_->FlushIOBuffers();
    return Status::Ok();
  });
}

Status LibSerialPort::Reset() {
  std::lock_guard<std::mutex> lock(write_mu_);
  return Guard(path_ + " DTR reset", [&]() -> Status {
    try {
      port_->SetDTR(false);
    } catch (const std::exception& e) {
      return {Code::kUnsupported, std::string("port has no DTR line: ") + e.what()};
    }
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(options_.dtr_pulse_ms));
    port_->SetDTR(true);
    return Status::Ok();
  });
}

}  // namespace er::hal
