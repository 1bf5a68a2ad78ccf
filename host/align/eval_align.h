#pragma once
// Scoring the alignment on a capture with ground truth (MeshLab's protocol): start from the
// true poses perturbed to a chosen RMS reprojection error of the mesh vertices, align, and count
// the runs that end within `success_px` of the truth.
#include <cstdint>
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
  // Views scored (frame seqs); empty: every colour frame.
  std::vector<std::uint64_t> seqs;
  // Only the views the data set marks as clean silhouettes (an imported Middlebury capture's
  // capture.json $.import.files[].good_silhouette); refused on a capture that marks none.
  bool good_views_only = false;
  AlignOptions align;              // mode is set per run from `modes`

  Status Check() const;
};

// Whether the capture records a rig calibration ($.camera.cam_from_table) that rig mode and the
// tagged-angle initial poses need. An imported capture (etex import middlebury) has none: its
// truth is the data set's own per-view calibration, ground_truth/poses.json, scored in frame mode.
bool HasRigCalibration(const Dataset& ds);

// {"estimator":..., "bands":[{"band_px":[lo,hi], "mode":..., "trials":N, "frames":M,
//   "success_rate":..., "median_start_px":..., "median_final_px":..., "p90_final_px":...,
//   "seconds_per_frame":...}, ...]}. Throws er::Error when the capture has no ground truth, when
// rig mode is asked of a capture without a rig calibration, or when no view is left to score.
nlohmann::json EvaluateAlignment(const Dataset& ds, const EvalAlignOptions& o);

}  // namespace er
