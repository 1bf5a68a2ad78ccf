#pragma once
// A byte stream to a motion board: libserial on a tty, or a pseudo-terminal to a simulator.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/clock.h"
#include "common/status.h"

namespace er::hal {

class SerialPort {
 public:
  virtual ~SerialPort() = default;
  virtual Status Write(const std::string& bytes) = 0;
  // Reads one line (without the line ending) or times out with kTimeout.
  virtual Status ReadLine(std::string& line, Nanos timeout) = 0;
  // Drops whatever is buffered in both directions.
  virtual Status Flush() = 0;
  // Pulses DTR / sends the board's reset byte, as the backend knows how.
  virtual Status Reset() { return {Code::kUnsupported, "reset not supported"}; }
  virtual std::string Name() const = 0;
};

}  // namespace er::hal
