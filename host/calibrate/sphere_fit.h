#pragma once
// A sphere through 3-D points: the algebraic fit (x^2 + y^2 + z^2 + D x + E y + F z + G = 0 by
// linear least squares) to start, then Gauss-Newton on the geometric residuals |p - c| - r with
// outliers rejected beyond a multiple of a robust sigma and the fit redone until the inliers
// stop changing. Open3D has no sphere fit (its RANSAC fits planes only), so this is ours.
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "common/status.h"

namespace er {

struct SphereFitOptions {
  int min_points = 20;              // fewer (before or after rejection): refused
  double outlier_sigmas = 3.0;      // a point whose residual exceeds this many sigmas is left out
  // The sigma the rejection uses is at least this: far below any scanner's noise, it keeps
  // exact points (residuals of rounding size) from being cut by rounding.
  double min_sigma_m = 1e-6;
  int max_rounds = 10;              // rejection rounds before giving up on a stable inlier set
  int max_iterations = 50;          // Gauss-Newton steps per round before it counts as diverged
  double step_tolerance_m = 1e-10;  // a step shorter than this has converged
  Status Check() const;
};

struct SphereFit {
  Vec3 centre = Vec3::Zero();       // the points' frame, metres
  double radius = 0;                // metres
  double rms = 0;                   // inliers' geometric residual, metres
  double sigma = 0;                 // the robust sigma the last rejection used (floored), metres
  int points = 0;                   // given
  int inliers = 0;                  // used by the final fit
  int rounds = 0;                   // rejection rounds run
  nlohmann::json ToJson() const;
};

// The algebraic fit alone; throws er::Error (Code::kFault) when the points are degenerate
// (fewer than 4, or all on one plane).
SphereFit FitSphereAlgebraic(const std::vector<Vec3>& points);

// Throws er::Error (Code::kFault) when there are too few points, the points are degenerate, or
// Gauss-Newton or the rejection does not converge.
SphereFit FitSphere(const std::vector<Vec3>& points, const SphereFitOptions& o);

}  // namespace er
