#pragma once
// How true the rig's scale is, measured on a reference ball (reference_object.h) with no other
// truth: the capture's line-laser profiles placed in the table frame by its recorded calibration
// (as host/reconstruct places them), the table top left out, a sphere fitted (sphere_fit.h) and
// its diameter held against the ball's. The profiles were triangulated on the rig against the
// calibration's laser planes and placed by its cam_from_table, so a plane off along its normal or
// a wrong focal length shows here as a ball of the wrong size, or as each laser drawing its own
// ball (the per-laser fits, and a large rms).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset.h"
#include "host/calibrate/plane_fit.h"
#include "host/calibrate/reference_object.h"
#include "host/calibrate/sphere_fit.h"

namespace er {

struct ScaleCheckOptions {
  // Points at or below this height above the table top belong to it (or to the ball's seat).
  double table_margin_m = 0.0005;
  // The table top is found, per laser, as the plane of its points below this height (table
  // frame): a calibration that is off lifts or tilts it, each laser by its own error, and the
  // margin is then kept above the plane that laser's points make.
  double table_band_m = 0.005;
  PlaneFitOptions table_plane;      // its RANSAC (0.5 mm inliers)
  double target_pct = 0.1;          // the diameter's error the rig aims to stay within
  SphereFitOptions fit;
  Status Check() const;
};

// One laser's points alone: where it puts the table top and the ball.
struct LaserSphere {
  std::string laser;                // the line name of the tag
  bool table_fitted = false;        // its table top found as a plane (else z = 0 is assumed)
  double table_height_mm = 0;       // the plane's height on the axis in the calibration's table frame
  double table_tilt_deg = 0;        // its tilt from the table frame's x-y plane
  int points = 0;                   // above its table top
  double diameter_mm = 0;           // 0 when its points do not fit a sphere
  Vec3 centre = Vec3::Zero();       // table frame, metres
  double rms_mm = 0;
  std::string note;                 // why there is no fit
};

struct ScaleCheck {
  int profiles = 0;                 // line-laser profiles read
  int points = 0;                   // their points above the table top
  SphereFit fit;                    // all lasers together, table frame (the rig's world at angle 0)
  double diameter_mm = 0;
  double axis_distance_mm = 0;      // the ball's centre from the table's axis
  std::vector<LaserSphere> lasers;  // each laser alone
  double laser_centres_mm = 0;      // largest distance between two lasers' centres
  std::optional<ReferenceObject> reference;
  // With a reference: measured minus reference diameter, and as a share of the reference.
  double error_mm = 0;
  double error_pct = 0;
  double target_pct = 0.1;
  bool within_target = false;       // |error_pct| <= target_pct
  nlohmann::json ToJson() const;
};

// Throws er::Error with Code::kNotFound when the capture has no line-laser range pass or its
// calibration no scanner_from_table, and Code::kFault when the sphere fit of all points fails
// (too few points above the table, no convergence).
ScaleCheck CheckScale(const Dataset& d, const std::optional<ReferenceObject>& reference,
                      const ScaleCheckOptions& o);

}  // namespace er
