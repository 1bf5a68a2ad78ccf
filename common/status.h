#pragma once
// The error policy of the capture path (common, hal, firmware): functions return a Status and
// never throw. Host stages may throw er::Error; etex's main turns either into a message and an
// exit code. Programming errors are not Statuses: they are asserts.
#include <stdexcept>
#include <string>
#include <utility>

namespace er {

enum class Code {
  kOk = 0,
  kInvalidArgument,  // a bad value from a config, a CLI or a peer
  kNotFound,         // a file, device or key that is not there
  kTimeout,          // a device or peer did not answer in time
  kIo,               // the OS refused a read, write, ioctl or socket call
  kDataLoss,         // bytes that fail a check: CRC, truncation, bad magic
  kUnsupported,      // a feature this backend or version does not have
  kAborted,          // stopped on request (button, signal)
  kFault,            // the hardware misbehaved: missed steps, alarm, hang
};

const char* CodeName(Code code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return {}; }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  // "timeout: camera did not deliver a frame in 2000 ms"
  std::string ToString() const;
  // Adds context in front: Status(kIo, "x").Prefixed("spool") -> "spool: x".
  Status Prefixed(const std::string& context) const;

 private:
  Code code_ = Code::kOk;
  std::string message_;
};

// Host-side exception carrying the same code, for stages that throw.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what, Code code = Code::kInvalidArgument)
      : std::runtime_error(what), code_(code) {}
  explicit Error(const Status& s) : std::runtime_error(s.message()), code_(s.code()) {}
  Code code() const { return code_; }

 private:
  Code code_;
};

// Throws er::Error when s is not ok; for host code that calls into common/hal.
inline void ThrowIfError(const Status& s) {
  if (!s.ok()) throw Error(s);
}

#define ER_RETURN_IF_ERROR(expr)        \
  do {                                  \
    ::er::Status er_status_ = (expr);   \
    if (!er_status_.ok()) return er_status_; \
  } while (0)

}  // namespace er
