#pragma once
// A laser's light plane from 3-D stripe points (camera frame): RANSAC over point triples for the
// inliers, then least squares (the smallest singular vector of the inliers' scatter), with the
// inliers re-chosen once by the refined plane.
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"

namespace er {

struct PlaneFitOptions {
  double inlier_mm = 0.5;       // a point within this of the plane counts as an inlier
  int iterations = 500;         // RANSAC triples tried
  std::uint64_t seed = 1;       // the triples are drawn from this (reproducible fits)
  Status Check() const;
};

struct PlaneFit {
  // n.X + d = 0 (metres), |n| = 1, sign chosen so that d >= 0 (the camera centre on the
  // positive side): the form of rig-config's calibration.laser.plane_cam.
  Vec3 normal = Vec3::UnitZ();
  double d = 0;
  double rms_mm = 0;            // inliers' distance from the plane
  int inliers = 0;
  int points = 0;
  std::vector<double> PlaneCam() const { return {normal.x(), normal.y(), normal.z(), d}; }
  nlohmann::json ToJson() const;
};

// Throws er::Error when fewer than 3 points, or no plane holds at least half of them.
PlaneFit FitPlaneRansac(const std::vector<Vec3>& points, const PlaneFitOptions& o);

}  // namespace er
