#include "host/info/info.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "common/dataset_json.h"

namespace er {
namespace {

double WrapDeg(double d) {
  double w = std::fmod(d + 180.0, 360.0);
  if (w < 0) w += 360.0;
  return w - 180.0;
}

// Frames of one pass under one light with one laser on ("" none) at one board tilt (-1 none).
struct Key {
  std::string pass;
  int light = -1;
  std::string laser;
  int tilt = -1;
  bool operator<(const Key& o) const {
    return std::tie(pass, light, laser, tilt) < std::tie(o.pass, o.light, o.laser, o.tilt);
  }
};

Key KeyOf(const FrameTag& t) {
  return {PassName(t.pass), t.pass == Pass::kRange ? -1 : t.light_id, t.laser, t.board_tilt};
}

// Expected frames per (pass, light) from the session start's "passes".
std::map<Key, int> ExpectedGroups(const nlohmann::json& capture) {
  std::map<Key, int> out;
  const nlohmann::json& passes = json::Field(capture, "passes");
  if (!passes.is_array()) return out;
  for (const auto& p : passes) {
    if (!p.is_object() || !p.contains("count") || !p["count"].is_number_integer()) continue;
    const std::string pass = json::Str(p, "pass");
    // A white-card pass takes its count at each exposure of its bracket.
    const int exposures = p.contains("exposures") && p["exposures"].is_array()
                              ? std::max<int>(1, static_cast<int>(p["exposures"].size()))
                              : 1;
    const int count = p["count"].get<int>() * exposures;
    std::vector<int> lights;
    if (pass != "range" && p.contains("lights") && p["lights"].is_array())
      for (const auto& l : p["lights"])
        if (l.is_number_integer()) lights.push_back(l.get<int>());
    if (lights.empty()) lights.push_back(-1);
    // One frame per stop for each laser a stop records (absent: one, no laser).
    std::vector<std::string> lasers;
    if (p.contains("lasers") && p["lasers"].is_array())
      for (const auto& l : p["lasers"])
        if (l.is_string()) lasers.push_back(l.get<std::string>());
    if (lasers.empty() && pass != "range") lasers.push_back("");
    // Lights whose stops give the laser frames (a calibration pass: its first); absent: every light.
    std::vector<int> laser_lights = lights;
    if (p.contains("laser_lights") && p["laser_lights"].is_array()) {
      laser_lights.clear();
      for (const auto& l : p["laser_lights"])
        if (l.is_number_integer()) laser_lights.push_back(l.get<int>());
    }
    int tilts = 1;
    if (p.contains("board_tilts") && p["board_tilts"].is_number_integer())
      tilts = std::max(1, p["board_tilts"].get<int>());
    for (int l : lights)
      for (const std::string& laser : lasers) {
        if (!laser.empty() && std::find(laser_lights.begin(), laser_lights.end(), l) == laser_lights.end()) continue;
        for (int tilt = 0; tilt < tilts; ++tilt)
          out[{pass, l, laser, p.contains("board_tilts") ? tilt : -1}] += count;
      }
  }
  return out;
}

std::string JoinInts(const std::vector<int>& v, std::size_t max_items = 20) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < max_items; ++i)
    s += (i ? ", " : "") + std::to_string(v[i]);
  if (v.size() > max_items) s += ", ... (" + std::to_string(v.size()) + " in all)";
  return s;
}

std::string GroupName(const PassCoverage& c) { return c.Name(); }

PassCoverage Cover(const Key& key, std::vector<const FrameTag*> frames, int expected) {
  PassCoverage c;
  c.pass = key.pass;
  c.light_id = key.light;
  c.laser = key.laser;
  c.board_tilt = key.tilt;
  c.frames = static_cast<int>(frames.size());
  c.expected = expected;
  std::sort(frames.begin(), frames.end(), [](const FrameTag* a, const FrameTag* b) {
    return a->step_index != b->step_index ? a->step_index < b->step_index : a->seq < b->seq;
  });
  std::vector<double> steps;
  int max_step = -1;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const FrameTag& t = *frames[i];
    if (i == 0 || t.commanded_angle_deg < c.min_deg) c.min_deg = t.commanded_angle_deg;
    if (i == 0 || t.commanded_angle_deg > c.max_deg) c.max_deg = t.commanded_angle_deg;
    const double err = std::abs(WrapDeg(t.measured_angle_deg - t.commanded_angle_deg));
    if (c.worst_step < 0 || err > c.max_angle_error_deg) {
      c.max_angle_error_deg = err;
      c.worst_step = t.step_index;
    }
    if (i > 0) {
      if (t.step_index == frames[i - 1]->step_index) {
        if (c.duplicate_steps.empty() || c.duplicate_steps.back() != t.step_index)
          c.duplicate_steps.push_back(t.step_index);
        continue;
      }
      // Per step index, so a missing stop does not look like a double step.
      steps.push_back((t.commanded_angle_deg - frames[i - 1]->commanded_angle_deg) /
                      (t.step_index - frames[i - 1]->step_index));
    }
    max_step = std::max(max_step, t.step_index);
  }
  if (!steps.empty()) {
    std::vector<double> sorted = steps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    c.step_deg = sorted[sorted.size() / 2];
    for (double s : steps) c.uniform = c.uniform && std::abs(s - c.step_deg) < 1e-6;
  }
  const int upto = expected >= 0 ? expected : max_step + 1;
  std::vector<bool> have(static_cast<std::size_t>(std::max(upto, 0)), false);
  for (const FrameTag* t : frames)
    if (t->step_index >= 0 && t->step_index < upto) have[t->step_index] = true;
  for (int i = 0; i < upto; ++i)
    if (!have[i]) c.missing_steps.push_back(i);
  return c;
}

}  // namespace

std::string PassCoverage::Name() const {
  return pass + (light_id >= 0 ? " light " + std::to_string(light_id) : "") +
         (laser.empty() ? "" : " laser " + laser) +
         (board_tilt >= 0 ? " tilt " + std::to_string(board_tilt) : "");
}

InfoReport BuildInfo(const Dataset& d) {
  InfoReport r;
  r.dir = d.dir;
  r.session_id = d.summary.session_id;
  r.status = d.summary.status;
  r.profile = d.summary.profile;
  r.reason = d.summary.reason;
  r.received = d.summary.received;
  r.expected = d.summary.expected;
  r.missing_seqs = d.missing_seqs;
  r.problems = d.problems;

  std::map<Key, std::vector<const FrameTag*>> groups;
  for (const FrameTag& t : d.tags) groups[KeyOf(t)].push_back(&t);
  const std::map<Key, int> expected = ExpectedGroups(d.capture);
  for (const auto& [key, n] : expected) groups.try_emplace(key);
  for (const auto& [key, frames] : groups) {
    auto e = expected.find(key);
    PassCoverage c = Cover(key, frames, e == expected.end() ? -1 : e->second);
    if (!c.missing_steps.empty())
      r.problems.push_back(GroupName(c) + ": missing step index" +
                           (c.missing_steps.size() == 1 ? " " : "es ") +
                           JoinInts(c.missing_steps));
    if (!c.duplicate_steps.empty())
      r.problems.push_back(GroupName(c) + ": step index" +
                           (c.duplicate_steps.size() == 1 ? " " : "es ") +
                           JoinInts(c.duplicate_steps) + " stored more than once");
    r.passes.push_back(std::move(c));
  }
  if (r.status == "receiving")
    r.problems.push_back("session not complete: status receiving (no session end stored yet)");
  else if (r.status == "aborted")
    r.problems.push_back("session aborted" + (r.reason.empty() ? "" : ": " + r.reason));
  return r;
}

}  // namespace er
