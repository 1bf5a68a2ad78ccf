#pragma once
// A point light's position (table frame) from its shading on the calibration board's white
// paper (ShadingSample, light_samples.h). The model is a Lambertian surface lit by a point
// light with inverse-square falloff, plus an ambient term:
//   value = ambient + gain * max(0, n.(L - X)) / |L - X|^3
// (n the board's unit normal, X the board point, L the light). It is what the simulator renders
// (hal/sim/renderer.cpp ShadeBoard) and how a small lamp lights matt paper on a real rig; gain
// folds the lamp's power, the paper's albedo and the exposure together. Solved for L, gain and
// ambient by Levenberg-Marquardt (Eigen's, unsupported/: header-only, already a dependency; the
// project has no Ceres), from the typed-in position when there is one, else from the best of a
// grid of positions around the table.
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "common/status.h"
#include "host/calibrate/light_samples.h"

namespace er {

struct LightFitOptions {
  int min_views = 3;              // views with samples a light needs
  int min_samples = 500;          // samples over all its views
  // The light's own share of the values (gain * shading, 5th to 95th percentile of the samples)
  // must span this much linear intensity: less, and the light did not light the board.
  double min_contrast = 0.02;
  int max_iterations = 200;       // Levenberg-Marquardt: at most 10 x this many evaluations of the residuals
  Status Check() const;
};

struct LightFit {
  int id = 0;
  Vec3 position_table = Vec3::Zero();  // metres
  double gain = 0;                // linear intensity x m^2
  double ambient = 0;             // linear intensity
  double rms = 0;                 // residual, linear intensity
  double contrast = 0;            // see LightFitOptions::min_contrast
  int samples = 0;
  int views = 0;
  nlohmann::json ToJson() const;  // calibration.json's residuals.lights[id]
};

// The model's value for one sample.
double LightModel(const Vec3& light_table, double gain, double ambient, const ShadingSample& s);

// `views`: each lasers-off frame's samples under light `id`. `initial`: the typed-in position,
// or null. Throws er::Error (kNotFound) naming what is missing when the light cannot be fitted.
LightFit FitLightPosition(int id, const std::vector<std::vector<ShadingSample>>& views, const Vec3* initial,
                          const LightFitOptions& o);

}  // namespace er
