#pragma once
// `etex info`: what a capture folder holds and what is wrong with it.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset.h"

namespace er {

// The frames of one pass under one light (range passes: light -1), with one laser on ("" none)
// at one board tilt (-1 none).
struct PassCoverage {
  std::string pass;                 // "range" | "colour" | "calibration"
  int light_id = -1;
  std::string laser;
  int board_tilt = -1;
  int frames = 0;
  int expected = -1;                // from the session start's passes; -1 when unknown
  double min_deg = 0;               // commanded angles
  double max_deg = 0;
  double step_deg = 0;              // median step between consecutive commanded angles
  bool uniform = true;              // every step equals step_deg (within 1e-6 deg)
  double max_angle_error_deg = 0;   // max |measured - commanded|, wrapped to [-180, 180]
  int worst_step = -1;              // step index of that maximum
  std::vector<int> missing_steps;   // step indices 0..expected-1 (or ..max) not stored
  std::vector<int> duplicate_steps; // step indices stored more than once
  // "range laser laser_left", "colour light 0", "calibration light 0 laser laser_right tilt 1"
  std::string Name() const;
};

struct InfoReport {
  std::string dir;
  std::string session_id;
  std::string status;               // receiving | complete | aborted
  std::string profile;
  std::string reason;               // the session end's reason, if any
  std::map<std::string, int> received;
  std::map<std::string, int> expected;
  std::vector<PassCoverage> passes;
  std::vector<std::uint64_t> missing_seqs;
  std::vector<std::string> problems;  // the dataset's, then missing steps and the session status

  bool complete() const { return status == "complete"; }
  // 0: sound and complete; 1: problems (named in `problems`).
  int ExitCode() const { return problems.empty() ? 0 : 1; }
};

InfoReport BuildInfo(const Dataset& d);
std::string FormatInfo(const InfoReport& r);
nlohmann::json InfoToJson(const InfoReport& r);

}  // namespace er
