#include <cstdio>
#include <sstream>

#include "host/info/info.h"

namespace er {
namespace {

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string SeqRuns(const std::vector<std::uint64_t>& seqs) {
  std::string out;
  for (std::size_t i = 0; i < seqs.size();) {
    std::size_t j = i;
    while (j + 1 < seqs.size() && seqs[j + 1] == seqs[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += std::to_string(seqs[i]);
    if (i != j) {
      out += '-';
      out += std::to_string(seqs[j]);
    }
    i = j + 1;
  }
  return out;
}

}  // namespace

std::string FormatInfo(const InfoReport& r) {
  std::ostringstream o;
  o << "capture   " << r.dir << "\n";
  o << "session   " << (r.session_id.empty() ? "?" : r.session_id) << "  profile "
    << (r.profile.empty() ? "?" : r.profile) << "  status " << (r.status.empty() ? "?" : r.status)
    << (r.reason.empty() ? "" : " (" + r.reason + ")") << "\n";
  o << "frames   ";
  for (const char* p : {"range", "colour", "calibration"}) {
    const int have = r.received.count(p) ? r.received.at(p) : 0;
    const bool want = r.expected.count(p) > 0;
    if (!have && (!want || r.expected.at(p) == 0)) continue;
    o << " " << p << " " << have;
    if (want) o << "/" << r.expected.at(p);
  }
  o << "\n";
  for (const PassCoverage& c : r.passes) {
    o << "  " << c.Name() << ": " << c.frames << " frame" << (c.frames == 1 ? "" : "s");
    if (c.expected >= 0) o << " of " << c.expected;
    if (c.frames > 0) {
      o << ", commanded " << Fmt("%.3f", c.min_deg) << " .. " << Fmt("%.3f", c.max_deg)
        << " deg";
      if (c.frames > 1) o << " step " << Fmt("%.3f", c.step_deg) << (c.uniform ? "" : " (uneven)");
      o << ", max |measured - commanded| " << Fmt("%.4f", c.max_angle_error_deg) << " deg"
        << " (step " << c.worst_step << ")";
    }
    o << "\n";
  }
  o << "gaps      ";
  bool any_gap = false;
  if (!r.missing_seqs.empty()) {
    o << "seqs " << SeqRuns(r.missing_seqs);
    any_gap = true;
  }
  for (const PassCoverage& c : r.passes) {
    if (c.missing_steps.empty()) continue;
    o << (any_gap ? "; " : "") << c.Name() << " " << c.missing_steps.size() << " step(s)";
    any_gap = true;
  }
  o << (any_gap ? "" : "none") << "\n";
  if (r.problems.empty()) {
    o << "problems  none: the capture is sound and complete\n";
  } else {
    o << "problems  " << r.problems.size() << "\n";
    for (const std::string& p : r.problems) o << "  - " << p << "\n";
  }
  return o.str();
}

nlohmann::json InfoToJson(const InfoReport& r) {
  nlohmann::json passes = nlohmann::json::array();
  for (const PassCoverage& c : r.passes) {
    passes.push_back({{"pass", c.pass},
                      {"light_id", c.light_id},
                      {"laser", c.laser},
                      {"board_tilt", c.board_tilt},
                      {"frames", c.frames},
                      {"expected", c.expected},
                      {"min_deg", c.min_deg},
                      {"max_deg", c.max_deg},
                      {"step_deg", c.step_deg},
                      {"uniform_step", c.uniform},
                      {"max_angle_error_deg", c.max_angle_error_deg},
                      {"worst_step", c.worst_step},
                      {"missing_steps", c.missing_steps},
                      {"duplicate_steps", c.duplicate_steps}});
  }
  return {{"dir", r.dir},
          {"session_id", r.session_id},
          {"status", r.status},
          {"profile", r.profile},
          {"reason", r.reason},
          {"received", r.received},
          {"expected", r.expected},
          {"passes", passes},
          {"missing_seqs", r.missing_seqs},
          {"problems", r.problems},
          {"sound_and_complete", r.problems.empty()}};
}

}  // namespace er
