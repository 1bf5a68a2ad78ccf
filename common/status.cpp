#include "common/status.h"

namespace er {

const char* CodeName(Code code) {
  switch (code) {
    case Code::kOk: return "ok";
    case Code::kInvalidArgument: return "invalid argument";
    case Code::kNotFound: return "not found";
    case Code::kTimeout: return "timeout";
    case Code::kIo: return "i/o error";
    case Code::kDataLoss: return "data loss";
    case Code::kUnsupported: return "unsupported";
    case Code::kAborted: return "aborted";
    case Code::kFault: return "fault";
  }
  return "unknown";
}

std::string Status::ToString() const {
  if (ok()) return "ok";
  return std::string(CodeName(code_)) + ": " + message_;
}

Status Status::Prefixed(const std::string& context) const {
  if (ok()) return *this;
  return Status(code_, context + ": " + message_);
}

}  // namespace er
