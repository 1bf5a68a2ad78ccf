#pragma once
// etex calibrate DATASET: the whole rig from a capture's calibration pass (the board standing on
// the turntable, every stop once with the lasers off and once with each laser alone on, in one
// or more board tilts). From the laser-off frames: the intrinsics (CalibrateIntrinsics, the same
// path as --images) and the board's pose at every stop; from those poses and the tagged angles:
// the table axis and cam_from_table (FitTableAxis); from each laser's on frame against the off
// frame of the same stop and tilt: stripe points on the board (StripePointsOnBoard), then the
// laser's plane (FitPlaneRansac). From each light's lasers-off frames (the pass runs its stops
// once per light, the laser frames only under the first): that light's position in the table
// frame from the board's shading (light_fit.h); the intrinsics, the axis and the stripes use the
// first light's frames only. A light that cannot be fitted keeps the position the capture's
// calibration typed in, with a warning and the reason in provenance.lights. From the white-card
// frames, when the capture has them: the camera's response, white balance and vignetting
// (photometry_fit.h), through which the lights' shading is read.
//
// calibration.json (CalibrationConfig::ToJson's schema plus residuals and provenance):
//   camera {intrinsics, cam_from_table}, scanner {intrinsics, scanner_from_table},
//   lasers [{line, plane_cam}], lights [{id, position_table}], photometry {...}, residuals {...},
//   provenance {...}
// The scanner section, for a line-laser rig: the profiles are in the camera frame
// (scanner_from_table = cam_from_table, so LineLaserOptions::scanner_from_cam is the identity)
// and the scanner's grid is the camera's pinhole scaled to $.range_scanner cols x rows.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/board_spec.h"
#include "common/dataset.h"
#include "host/calibrate/calibrate_images.h"
#include "host/calibrate/intrinsics_calibration.h"
#include "host/calibrate/light_fit.h"
#include "host/calibrate/light_samples.h"
#include "host/calibrate/photometry_fit.h"
#include "host/calibrate/plane_fit.h"
#include "host/calibrate/stripe_points.h"
#include "host/calibrate/table_axis.h"

namespace er {

struct SweepOptions {
  IntrinsicsOptions intrinsics;
  PlaneFitOptions plane;
  StripeOptions stripe;                // `vertical` is taken from $.range_scanner.stripe
  int min_stripe_points = 30;          // stripe points a laser needs over all its stops
  LightSampleOptions light_samples;
  LightFitOptions light;
  PhotometryFitOptions photometry;
  Status Check() const;
};

struct LightResult {
  int id = 0;
  bool fitted = false;                 // false: the typed-in position, kept (see note)
  Vec3 position_table = Vec3::Zero();  // metres, table frame
  LightFit fit;                        // when fitted
  int frames = 0;                      // lasers-off frames under this light
  int posed = 0;                       // of those, with a board pose
  std::string note;                    // when not fitted: why
};

struct LaserFit {
  std::string line;
  int frames = 0;                      // on frames with a usable off frame and board pose
  std::vector<Vec3> points;            // camera frame
  PlaneFit plane;
};

struct SweepCalibration {
  BoardSpec board;
  std::string dataset;
  int frames = 0;                      // calibration-pass frames in the capture
  std::vector<LeftOutImage> left_out;  // off frames where the board was not usable
  IntrinsicsResult intrinsics;
  std::vector<SweepStop> stops;        // one per used off frame, same order as intrinsics' views
  TableAxisFit axis;
  std::vector<LaserFit> lasers;
  // Every light with frames in the capture or a typed-in position, by id; a light with neither
  // a fit nor a typed-in position is left out (and warned about).
  std::vector<LightResult> lights;
  Intrinsics scanner;                  // see the header comment
  // From the white-card frames when the capture has them (`photometry_fitted`); otherwise the
  // capture's typed-in photometry. The lights' shading is read through it.
  PhotometryFit photometry;
  bool photometry_fitted = false;
  cv::Mat picture;
  nlohmann::json ToJson() const;       // calibration.json
};

// Throws er::Error (kInvalidArgument for a capture without a calibration pass; otherwise a
// runtime code) naming what is missing.
SweepCalibration CalibrateFromDataset(const Dataset& d, const BoardSpec& b, const SweepOptions& o);

// calibration.json and, next to it, <stem>-residuals.png, both atomically. Returns the picture's path.
std::string WriteSweepCalibration(const std::string& path, const SweepCalibration& c);

}  // namespace er
