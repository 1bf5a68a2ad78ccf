#pragma once
// Options of the alignment stage (`etex align`, `etex eval-align`): which properties feed the
// mutual information, how it is estimated, and how the pose search runs.
#include <string>
#include <vector>

#include "common/status.h"

namespace er {

enum class AlignMode { kFrame, kRig };
enum class AlignEstimator { kParzen, kHistogram };
enum class SilhouetteUse { kAuto, kOn, kOff };
const char* AlignModeName(AlignMode m);            // "frame" | "rig"
const char* AlignEstimatorName(AlignEstimator e);  // "parzen" | "histogram"
bool ParseAlignMode(const std::string& s, AlignMode& out);
bool ParseAlignEstimator(const std::string& s, AlignEstimator& out);

struct AlignOptions {
  AlignMode mode = AlignMode::kFrame;             // one 6-DoF search per frame, or one rig
  AlignEstimator estimator = AlignEstimator::kParzen;
  // Model properties u(x): the laser reflectance and/or the surface normal in the camera frame.
  bool use_reflectance = true;
  bool use_normal = true;
  bool use_colour = false;            // image property v: RGB instead of intensity
  // Pixels with every channel at or below this (0..1) are background, smoothed apart from the
  // object (see AlignImage::SetSmoothing); negative: the image has no background to keep apart.
  double background_level = 0.016;
  double sharp_silhouette_px = 3;     // levels smoothed more than this blur the silhouette too

  // EMMA (Parzen windows, stochastic gradient).
  int samples_a = 250;                // N_A: points that build the densities (Eq. 3)
  int samples_b = 250;                // N_B: points the entropies are averaged over (Eq. 4)
  // Kernel standard deviations as fractions of the property's spread (its standard deviation over
  // the visible surface at the start pose), so they fit any image exposure or reflectance range.
  double kernel_v = 0.25;             // image intensity (or each colour channel)
  double kernel_reflectance = 0.25;
  double kernel_normal = 0.35;        // one isotropic width for the 3 normal components, absolute
  // Coarse to fine: Gaussian image smoothing sigma (pixels) per level, with iterations per level.
  // The last level (sigma 0: the raw image) polishes: sigma 1 alone leaves a bias of ~0.34 px
  // (median, rig started at the truth), the raw image ~0.22 px (exact gradient, AlignImage::Sample).
  std::vector<double> smoothing_px{8, 4, 2, 1, 0};
  std::vector<int> iterations{150, 150, 150, 200, 200};
  double step_px = 0.35;              // lambda at a level, in pixels per iteration per pixel of sigma
  double step_decay = 0.5;            // lambda falls to this fraction over each level
  double momentum = 0.8;              // gradient averaging (0: the paper's plain stochastic step)
  double converged_px = 0.004;        // per-iteration drift (pixels/sigma) below which a level ends
  int min_level_iterations = 40;      // a level runs at least this long before it may stop
  double average_fraction = 0.4;      // the final pose averages the last part of the finest level

  // Global search before either estimator's local search (coarse_search.h): a grid over the
  // translation across the image, then Nelder-Mead from the best cells, on downsampled images.
  bool coarse_search = true;
  std::vector<int> coarse_factors{8, 4};  // downsampling per level, coarse to fine
  double coarse_range_px = 80;        // half-width of the translation grid (full-resolution px)
  double coarse_step_px = 5;          // its spacing
  int coarse_starts = 4;              // grid cells refined (the worse half stops at each level)
  int coarse_evals = 200;             // Nelder-Mead evaluations per start per level
  int coarse_points = 40000;          // model points splatted at the finest coarse level
  int coarse_rig_frames = 8;          // rig mode: frames (evenly spread) the rig's search scores
  // The local search's first smoothing level after a coarse search (the coarse levels did the
  // work of the wider ones).
  int coarse_then_level = 1;

  // Histogram estimator (the MeshLab-style ablation).
  int histogram_bins = 64;            // per axis of the joint histogram (u = reflectance)
  int histogram_samples = 6000;       // fixed surface points per level (visibility per level)
  int nm_max_evals = 1600;            // Nelder-Mead evaluations per level
  double nm_initial_px = 1.5;         // initial simplex size, pixels per pixel of sigma

  // Rig mode: shared cam_from_table (6 DoF), optionally the table axis (tilt and offset, 4 DoF),
  // plus one angle correction per frame.
  bool rig_axis = false;
  bool rig_angles = true;
  int rig_samples = 100;              // N_A = N_B per frame per iteration
  // The finest level runs longer: its average is what the per-frame angles keep, and 60 steps left
  // one frame of 120 at 0.73 px (measured on the default capture; 150: worst 0.29 px).
  std::vector<int> rig_iterations{60, 60, 60, 100, 150};
  double rig_step_px = 0.35;          // as step_px, for the rig's parameters

  // Visibility and refusals.
  int pool_points = 60000;            // surface points drawn once (by area) to sample from
  int min_visible = 60;               // fewer visible model points in an image: refuse it
  double border_px = 2;               // points this close to the image border count as unseen
  // Points seen more obliquely than this (cosine normal/ray) count as unseen: near the rim the
  // mesh and the image's anti-aliasing disagree most, and keeping them biases the MI optimum
  // (measured: the mean gradient at the true pose falls 3-4x at 0.3).
  double min_facing = 0.3;
  // A light the capture's calibration records (calibration.json $.lights[], the frame's tagged
  // light id), placed in the world at the frame's table angle; without one these do nothing.
  // The one-sided light's cast shadows and shading are what biased the MI optimum (measured on
  // the default capture, rig mode started at the truth: median 0.22 px without, 0.10-0.11 with
  // both; the shadow test alone 0.20-0.24).
  bool light_shadows = true;          // leave out sample points in the light's cast shadow
  bool light_shading = true;          // model property: the predicted shading (light_model.h)
  double kernel_shading = 0.25;       // its kernel width, fraction of its spread
  double shading_ambient = 0.06;      // predicted shading: ambient fraction of the albedo
  double shading_specular = 0.0;      // ... Blinn-Phong highlight weight (0: Lambertian)
  double shading_shininess = 60.0;    // ... and exponent
  // Silhouette term (rim_sample.h; Parzen, both modes; the histogram estimator's coarse search is
  // silhouette-aware already): the MI of an in/out label of point pairs straddling the model's
  // outline with the image's object mask, added to the properties' MI. Texture is cut by the
  // outline of the mesh actually used, and this fits that outline: on the demo's reconstructed
  // mesh, compression on rig-aligned poses loses 0.004 error per pixel against the true poses with
  // it, 0.160 without (docs/alignment.md); on a visual hull, whose normals are poor, it is what
  // makes alignment work at all. kAuto: on in rig mode, where it costs 0.15 s per frame, and in
  // frame mode without the reflectance; a laser model in frame mode meets its targets without it
  // at 1.5 s per frame, and the term adds about 40 % there.
  SilhouetteUse silhouette = SilhouetteUse::kAuto;
  // Whether the search adds the term, by the rule above.
  bool UseSilhouette() const {
    if (estimator != AlignEstimator::kParzen || silhouette == SilhouetteUse::kOff) return false;
    return silhouette == SilhouetteUse::kOn || mode == AlignMode::kRig || !use_reflectance;
  }
  int silhouette_pairs = 100;         // pairs per sample (A and B each), frame mode; rig mode: rig_samples / 2
  double silhouette_weight = 1.0;     // its MI's weight against the properties'
  double silhouette_offset_px = 1.0;  // pairs sit at least this far either side of the outline
  double silhouette_min_sigma_px = 1.0;  // the rim's image is smoothed at least this much
  double silhouette_rim_facing = 0.15;   // rim points: |cosine normal/ray| below this
  // The object is what lies above this level (0..1) in the image the term reads; negative: above
  // background_level. A dark cloth or stand behind the object needs a level above it.
  double silhouette_level = -1;
  // Evaluation of MI before/after (fixed sample, finest smoothing).
  int report_samples = 800;

  unsigned seed = 1;                  // every random draw derives from it (and the frame's seq)
  int threads = 1;                    // frames aligned at once (per-frame mode)

  Status Check() const;
};

}  // namespace er
