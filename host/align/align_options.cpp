#include "host/align/align_options.h"

#include <cmath>

namespace er {

const char* AlignModeName(AlignMode m) { return m == AlignMode::kRig ? "rig" : "frame"; }
const char* AlignEstimatorName(AlignEstimator e) {
  return e == AlignEstimator::kHistogram ? "histogram" : "parzen";
}
bool ParseAlignMode(const std::string& s, AlignMode& out) {
  if (s == "frame") out = AlignMode::kFrame;
  else if (s == "rig") out = AlignMode::kRig;
  else return false;
  return true;
}
bool ParseAlignEstimator(const std::string& s, AlignEstimator& out) {
  if (s == "parzen") out = AlignEstimator::kParzen;
  else if (s == "histogram") out = AlignEstimator::kHistogram;
  else return false;
  return true;
}

Status AlignOptions::Check() const {
  auto bad = [](const std::string& what) { return Status(Code::kInvalidArgument, "align options: " + what); };
  if (!use_reflectance && !use_normal && !light_shading)
    return bad("use at least one model property (reflectance, normal, light shading)");
  if (estimator == AlignEstimator::kHistogram && !use_reflectance)
    return bad("the histogram estimator needs the reflectance as its model property");
  if (samples_a < 8 || samples_b < 8 || samples_a > 20000 || samples_b > 20000)
    return bad("samples_a and samples_b must be in 8..20000");
  if (!(kernel_v > 0) || !(kernel_reflectance > 0) || !(kernel_normal > 0))
    return bad("kernel widths must be positive");
  if (smoothing_px.empty() || smoothing_px.size() != iterations.size())
    return bad("smoothing_px and iterations need one entry per level");
  if (rig_iterations.size() != smoothing_px.size())
    return bad("rig_iterations needs one entry per smoothing level");
  for (double s : smoothing_px)
    if (!(s >= 0) || s > 64) return bad("smoothing_px entries must be in 0..64");
  for (int n : iterations)
    if (n < 0) return bad("iterations must be >= 0");
  for (int n : rig_iterations)
    if (n < 0) return bad("rig_iterations must be >= 0");
  if (!(step_px > 0) || !(rig_step_px > 0)) return bad("step_px and rig_step_px must be positive");
  if (!(step_decay > 0) || step_decay > 1) return bad("step_decay must be in (0, 1]");
  if (!(momentum >= 0) || momentum >= 1) return bad("momentum must be in [0, 1)");
  if (!(converged_px >= 0)) return bad("converged_px must be >= 0");
  if (min_level_iterations < 1) return bad("min_level_iterations must be >= 1");
  if (!(average_fraction >= 0) || average_fraction >= 1) return bad("average_fraction must be in [0, 1)");
  if (histogram_bins < 8 || histogram_bins > 256) return bad("histogram_bins must be in 8..256");
  if (histogram_samples < 50) return bad("histogram_samples must be >= 50");
  if (nm_max_evals < 10) return bad("nm_max_evals must be >= 10");
  if (!(nm_initial_px > 0)) return bad("nm_initial_px must be positive");
  if (rig_samples < 8) return bad("rig_samples must be >= 8");
  if (pool_points < 1000) return bad("pool_points must be >= 1000");
  if (min_visible < 8) return bad("min_visible must be >= 8");
  if (!(min_facing >= 0) || min_facing >= 1) return bad("min_facing must be in [0, 1)");
  if (!(border_px >= 0)) return bad("border_px must be >= 0");
  if (report_samples < 50) return bad("report_samples must be >= 50");
  if (silhouette_pairs < 8 || silhouette_pairs > 20000) return bad("silhouette_pairs must be in 8..20000");
  if (!(silhouette_weight > 0) || silhouette_weight > 100) return bad("silhouette_weight must be in (0, 100]");
  if (!(silhouette_offset_px > 0) || silhouette_offset_px > 50) return bad("silhouette_offset_px must be in (0, 50]");
  if (!(silhouette_min_sigma_px >= 0) || silhouette_min_sigma_px > 64)
    return bad("silhouette_min_sigma_px must be in 0..64");
  if (!(silhouette_rim_facing > 0) || silhouette_rim_facing >= 1) return bad("silhouette_rim_facing must be in (0, 1)");
  if (!(silhouette_level < 1)) return bad("silhouette_level must be < 1 (negative: background_level)");

  if (!(sharp_silhouette_px >= 0)) return bad("sharp_silhouette_px must be >= 0");
  if (!(background_level < 1)) return bad("background_level must be < 1 (negative: none)");
  if (coarse_factors.empty()) return bad("coarse_factors needs at least one level");
  for (std::size_t i = 0; i < coarse_factors.size(); ++i)
    if (coarse_factors[i] < 1 || coarse_factors[i] > 64 || (i > 0 && coarse_factors[i] > coarse_factors[i - 1]))
      return bad("coarse_factors must be in 1..64, coarse to fine");
  if (!(coarse_range_px >= 0) || !(coarse_step_px > 0)) return bad("coarse_range_px >= 0 and coarse_step_px > 0");
  if (coarse_starts < 1 || coarse_evals < 10 || coarse_points < 1000 || coarse_rig_frames < 1)
    return bad("coarse_starts >= 1, coarse_evals >= 10, coarse_points >= 1000, coarse_rig_frames >= 1");
  if (coarse_then_level < 0 || coarse_then_level >= static_cast<int>(smoothing_px.size()))
    return bad("coarse_then_level must name a smoothing level");
  if (!(kernel_shading > 0)) return bad("kernel_shading must be positive");
  if (!(shading_ambient >= 0) || shading_ambient > 1) return bad("shading_ambient must be in 0..1");
  if (!(shading_specular >= 0) || shading_specular > 10) return bad("shading_specular must be in 0..10");
  if (!(shading_shininess >= 1) || shading_shininess > 10000) return bad("shading_shininess must be in 1..10000");
  if (threads < 1 || threads > 64) return bad("threads must be in 1..64");
  return Status::Ok();
}

}  // namespace er
