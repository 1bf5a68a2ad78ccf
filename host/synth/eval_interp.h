#pragma once
// Held-out interpolation (`etex eval-interp`): compress only every (train/test)-th of the frames
// on the test grid, synthesise the held-out ones at their own poses from coefficients
// interpolated in eigenspace, and compare them with the real images; score two image-based
// baselines on the same frames (view_reproject.h): the nearest training view re-projected onto
// the mesh, and the cross-fade of the two nearest, weighted by angle.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/synth/compress_job.h"
#include "host/synth/interp.h"

namespace er {

struct EvalInterpOptions {
  // Table-angle spacing of the training frames (degrees); a multiple of test_step_deg.
  double train_step_deg = 12.0;
  // Spacing of the evaluated grid (degrees); a multiple of the capture's own angle step.
  double test_step_deg = 3.0;
  // Curve through the G rows.
  InterpMethod method = InterpMethod::kCubic;
  // The compression of the training frames (compress.out = where the model goes; its
  // `evaluate` is ignored: the training poses are not scored).
  CompressJobOptions compress;
  // Real pixels brighter than this (largest channel) count as object.
  int background_level = 12;
  // Worker threads for synthesis and the baselines; 0 = hardware concurrency.
  int threads = 0;

  Status Check() const;
};

// Frame indices (into `frames`, in step order) of the training and held-out sets; throws
// er::Error (kInvalidArgument) when the steps do not fit the capture's angle step.
void SplitFrames(const std::vector<CellFrame>& frames, const EvalInterpOptions& options,
                 std::vector<std::size_t>& train, std::vector<std::size_t>& test);

// Keys: psnr_interp_db, psnr_nearest_db, psnr_crossfade_db, error_per_pixel_interp,
// error_per_pixel_nearest, error_per_pixel_crossfade (+ _interior variants without silhouette
// pixels), margin_db (interp - nearest), frames (held out), train_frames, per_frame, seconds.
nlohmann::json RunEvalInterp(const TriMesh& mesh, const std::string& mesh_path,
                             const std::vector<CellFrame>& frames, const FrameLoader& load,
                             const EvalInterpOptions& options);

}  // namespace er
