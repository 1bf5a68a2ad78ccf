#pragma once
// The GRBL 1.1 serial protocol as the driver reads it: one classified line at a time, status
// reports, settings, and what error and alarm codes mean. Parsing is strict on purpose: a line
// damaged on the wire must fail to parse rather than yield a wrong position.
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace er::hal::grbl {

// GRBL's realtime commands: single bytes acted on at once, outside the line protocol.
constexpr char kStatusQuery = '?';
constexpr char kFeedHold = '!';
constexpr char kCycleStart = '~';
constexpr char kSoftReset = 0x18;

struct StatusReport {
  std::string state;           // "Idle", "Run", "Hold", "Jog", "Alarm", "Door", "Check", "Home", "Sleep"
  int substate = -1;           // "Hold:1" -> 1
  std::vector<double> mpos;    // machine position, when the report carries MPos
  std::vector<double> wpos;    // work position, when it carries WPos
  std::vector<double> wco;     // work coordinate offset, when this report carries one
};

enum class LineKind {
  kOk,        // "ok"
  kError,     // "error:N"
  kAlarm,     // "ALARM:N"
  kStatus,    // "<...>" that parsed
  kBanner,    // "Grbl 1.1h ['$' for help]"
  kSetting,   // "$N=value"
  kMessage,   // "[...]" feedback (MSG, G54 offsets, ...)
  kEmpty,
  kUnknown,   // anything else: damaged or unexpected
};

struct Line {
  LineKind kind = LineKind::kUnknown;
  int code = 0;              // error / alarm number; setting number
  double value = 0;          // setting value
  StatusReport status;       // kStatus
  std::string text;          // the line as read; banner version for kBanner
};

Line ParseLine(const std::string& text);

// Strict "<State|Field:v,v,v|...>" parser; nullopt when any part is malformed.
std::optional<StatusReport> ParseStatus(const std::string& text);

// "[G54:1.000,2.000,3.000]" -> {"G54", {1,2,3}}; nullopt otherwise.
std::optional<std::pair<std::string, std::vector<double>>> ParseOffset(const std::string& text);

// Human meaning of GRBL 1.1 codes, e.g. AlarmMeaning(1) = "hard limit triggered ...".
std::string AlarmMeaning(int code);
std::string ErrorMeaning(int code);
// Errors a command damaged on the wire produces (bad word, bad number, unknown command,
// repeated word, ...): resending the intact command is the fix. Others are real refusals.
bool IsTransmissionError(int code);

// Axis letter -> index in status positions and settings ($100 + index).
int AxisIndex(const std::string& axis);

}  // namespace er::hal::grbl
