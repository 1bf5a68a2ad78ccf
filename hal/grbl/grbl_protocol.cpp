#include "hal/grbl/grbl_protocol.h"

#include <cctype>
#include <cstdlib>
#include <set>

namespace er::hal::grbl {
namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

// "-12.345": optional sign, digits, optional fraction. No exponents, no spaces: GRBL never
// prints them, so seeing one means the line was damaged.
bool ParseNumber(const std::string& s, double& out) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  std::size_t digits = 0;
  bool dot = false;
  for (; i < s.size(); ++i) {
    if (std::isdigit(static_cast<unsigned char>(s[i]))) {
      ++digits;
    } else if (s[i] == '.' && !dot) {
      dot = true;
    } else {
      return false;
    }
  }
  if (digits == 0) return false;
  out = std::strtod(s.c_str(), nullptr);
  return true;
}

// A coordinate as GRBL prints it (report.c, N_DECIMAL_COORDVALUE_MM / _INCH): sign, digits, a
// point and exactly 3 (mm) or 4 (inch) decimals. A dropped '.' or decimal on the wire ("120000"
// for "120.000") would otherwise parse as a valid, far-off position.
bool ParseCoordinate(const std::string& s, double& out) {
  const std::size_t dot = s.find('.');
  if (dot == std::string::npos) return false;
  const std::size_t decimals = s.size() - dot - 1;
  if (decimals != 3 && decimals != 4) return false;
  return ParseNumber(s, out);
}

bool ParseInt(const std::string& s, int& out) {
  if (s.empty() || s.size() > 4) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  out = std::atoi(s.c_str());
  return true;
}

bool ParseNumbers(const std::string& s, std::vector<double>& out, std::size_t min_count,
                  bool coordinates = false) {
  out.clear();
  for (const std::string& part : Split(s, ',')) {
    double v = 0;
    if (!(coordinates ? ParseCoordinate(part, v) : ParseNumber(part, v))) return false;
    out.push_back(v);
  }
  return out.size() >= min_count && out.size() <= 6;
}

bool IsKey(const std::string& s) {
  if (s.empty() || s.size() > 4) return false;
  for (char c : s)
    if (!std::isalpha(static_cast<unsigned char>(c))) return false;
  return true;
}

}  // namespace

std::optional<StatusReport> ParseStatus(const std::string& text) {
  if (text.size() < 3 || text.front() != '<' || text.back() != '>') return std::nullopt;
  const std::vector<std::string> fields = Split(text.substr(1, text.size() - 2), '|');
  StatusReport r;
  {
    static const std::set<std::string> kStates = {"Idle", "Run",   "Hold",  "Jog", "Alarm",
                                                  "Door", "Check", "Home", "Sleep"};
    const std::vector<std::string> st = Split(fields[0], ':');
    if (st.size() > 2 || !kStates.count(st[0])) return std::nullopt;
    r.state = st[0];
    if (st.size() == 2 && !ParseInt(st[1], r.substate)) return std::nullopt;
  }
  for (std::size_t i = 1; i < fields.size(); ++i) {
    const std::size_t colon = fields[i].find(':');
    if (colon == std::string::npos) return std::nullopt;
    const std::string key = fields[i].substr(0, colon);
    const std::string value = fields[i].substr(colon + 1);
    if (!IsKey(key)) return std::nullopt;
    std::vector<double> nums;
    if (key == "MPos") {
      if (!ParseNumbers(value, r.mpos, 3, true)) return std::nullopt;
    } else if (key == "WPos") {
      if (!ParseNumbers(value, r.wpos, 3, true)) return std::nullopt;
    } else if (key == "WCO") {
      if (!ParseNumbers(value, r.wco, 3, true)) return std::nullopt;
    } else if (key == "FS" || key == "F" || key == "Bf" || key == "Ov" || key == "Ln") {
      if (!ParseNumbers(value, nums, 1)) return std::nullopt;
    }
  }
  if (r.mpos.empty() == r.wpos.empty()) return std::nullopt;  // exactly one position field
  return r;
}

std::optional<std::pair<std::string, std::vector<double>>> ParseOffset(const std::string& text) {
  if (text.size() < 4 || text.front() != '[' || text.back() != ']') return std::nullopt;
  const std::string body = text.substr(1, text.size() - 2);
  const std::size_t colon = body.find(':');
  if (colon == std::string::npos) return std::nullopt;
  std::vector<double> nums;
  if (!ParseNumbers(body.substr(colon + 1), nums, 1, true)) return std::nullopt;
  return std::make_pair(body.substr(0, colon), nums);
}

Line ParseLine(const std::string& text) {
  Line l;
  l.text = text;
  if (text.empty()) {
    l.kind = LineKind::kEmpty;
  } else if (text == "ok") {
    l.kind = LineKind::kOk;
  } else if (text.rfind("error:", 0) == 0) {
    l.kind = ParseInt(text.substr(6), l.code) ? LineKind::kError : LineKind::kUnknown;
  } else if (text.rfind("ALARM:", 0) == 0) {
    l.kind = ParseInt(text.substr(6), l.code) ? LineKind::kAlarm : LineKind::kUnknown;
  } else if (text.front() == '<') {
    if (auto s = ParseStatus(text)) {
      l.kind = LineKind::kStatus;
      l.status = *s;
    }
  } else if (text.rfind("Grbl ", 0) == 0 && text.size() > 8 &&
             std::isdigit(static_cast<unsigned char>(text[5])) &&
             text.find("['$' for help]") != std::string::npos) {
    l.kind = LineKind::kBanner;
    l.text = text.substr(5, text.find(' ', 5) - 5);
  } else if (text.front() == '$') {
    const std::size_t eq = text.find('=');
    if (eq != std::string::npos && ParseInt(text.substr(1, eq - 1), l.code) &&
        ParseNumber(text.substr(eq + 1), l.value))
      l.kind = LineKind::kSetting;
  } else if (text.front() == '[' && text.back() == ']') {
    l.kind = LineKind::kMessage;
  }
  return l;
}

std::string AlarmMeaning(int code) {
  static const std::map<int, std::string> kAlarms = {
      {1, "hard limit triggered; position is likely lost, re-homing is recommended"},
      {2, "motion target exceeds machine travel (soft limit)"},
      {3, "reset while in motion; position may be lost"},
      {4, "probe fail: probe not in the expected initial state"},
      {5, "probe fail: probe did not contact the workpiece"},
      {6, "homing fail: reset during the homing cycle"},
      {7, "homing fail: safety door opened during homing"},
      {8, "homing fail: pull-off travel failed to clear the limit switch"},
      {9, "homing fail: limit switch not found within the search distance"},
      {10, "homing fail: second limit switch of a dual axis not found"},
  };
  auto it = kAlarms.find(code);
  return it == kAlarms.end() ? "unknown alarm" : it->second;
}

std::string ErrorMeaning(int code) {
  static const std::map<int, std::string> kErrors = {
      {1, "G-code word without a letter"},
      {2, "bad or missing numeric value"},
      {3, "'$' command not recognised"},
      {4, "negative value where a positive one is expected"},
      {5, "homing is not enabled in the settings ($22)"},
      {6, "step pulse shorter than 3 us"},
      {7, "EEPROM read failed; defaults restored"},
      {8, "'$' command needs the machine idle"},
      {9, "G-code locked out during alarm or jog"},
      {10, "soft limits need homing enabled"},
      {11, "line too long"},
      {12, "setting exceeds the maximum step rate"},
      {13, "safety door opened"},
      {15, "jog target exceeds machine travel"},
      {16, "bad jog command"},
      {20, "unsupported or invalid G-code command"},
      {21, "two G-code commands from the same modal group"},
      {22, "feed rate not set"},
      {23, "command needs an integer value"},
      {24, "two commands both need the axis words"},
      {25, "repeated G-code word"},
      {26, "axis words missing"},
      {27, "line number out of range"},
      {28, "missing P or L value"},
      {33, "invalid motion target"},
      {36, "unused G-code words left in the block"},
  };
  auto it = kErrors.find(code);
  return it == kErrors.end() ? "unknown error" : it->second;
}

bool IsTransmissionError(int code) {
  static const std::set<int> kDamage = {1, 2, 3, 11, 20, 21, 22, 23, 24, 25, 26, 27, 28, 33, 36};
  return kDamage.count(code) > 0;
}

int AxisIndex(const std::string& axis) {
  static const std::string kAxes = "XYZABC";
  const std::size_t i = axis.size() == 1 ? kAxes.find(axis[0]) : std::string::npos;
  return i == std::string::npos ? -1 : static_cast<int>(i);
}

}  // namespace er::hal::grbl
