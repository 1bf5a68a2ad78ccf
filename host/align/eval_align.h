#pragma once
// Scoring the alignment on a capture with ground truth (MeshLab's protocol): start from the
// true poses perturbed to a chosen RMS reprojection error of the mesh vertices, align, and count
// the runs that end within `success_px` of the truth.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset.h"
#include "host/align/align_options.h"

namespace er {

struct EvalAlignOptions {
  int trials = 10;                 // per band and mode: frames (frame mode) or rig runs (rig mode)
  std::vector<std::pair<double, double>> bands{{10, 30}, {30, 60}};  // start RMS ranges, pixels
  std::vector<AlignMode> modes{AlignMode::kFrame, AlignMode::kRig};
  double success_px = 1.0;         // final RMS reprojection error counted as a success
  int rig_frames = 0;              // frames in a rig run, spread over the capture (0: all)
  double rig_angle_noise_deg = 0.2;  // rig runs: start angles = true + N(0, this)
  std::string mesh;                // model to align to; empty: <capture>/ground_truth/mesh.ply
  unsigned seed = 7;               // perturbations and frame choice
  AlignOptions align;              // mode is set per run from `modes`

  Status Check() const;
};

// {"estimator":..., "bands":[{"band_px":[lo,hi], "mode":..., "trials":N, "frames":M,
//   "success_rate":..., "median_start_px":..., "median_final_px":..., "p90_final_px":...,
//   "seconds_per_frame":...}, ...]}. Throws er::Error when the capture has no ground truth.
nlohmann::json EvaluateAlignment(const Dataset& ds, const EvalAlignOptions& o);

}  // namespace er
