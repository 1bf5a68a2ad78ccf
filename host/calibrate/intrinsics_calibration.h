#pragma once
// The camera's intrinsics and lens distortion from board views (cv::calibrateCamera, 5
// coefficients k1 k2 p1 p2 k3), with what judges them: RMS and per-view reprojection errors,
// the standard deviation of every intrinsic, how much of the image the corners cover and how far
// the board's tilts differ between views. Refuses (er::Error) a set of views that leaves the
// intrinsics undetermined.
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/board_spec.h"
#include "common/camera_model.h"
#include "common/geometry.h"
#include "host/calibrate/board_detect.h"

namespace er {

struct IntrinsicsOptions {
  int min_views = 6;            // usable views below this: refused
  int min_corners = 6;          // corners a view needs to count
  // The largest angle between two views' board normals must reach this: parallel views cannot
  // separate the focal length from the distance.
  double min_tilt_spread_deg = 10.0;
  double max_focal_rel_std = 0.005;  // std dev of fx (and fy) over fx beyond this: refused
  // k3 held at 0: where the corners cover only the middle of the image, a free k3 bends the
  // lens wildly outside it (the rig sweep's board turns in the middle of the image).
  bool fix_k3 = false;
  int coverage_cols = 16;       // the coverage grid over the image
  int coverage_rows = 12;
  Status Check() const;
};

struct CalibrationView {
  std::string name;             // the image's file name, for messages and the report
  BoardDetection detection;     // usable
};

struct IntrinsicsResult {
  Intrinsics camera;
  double rms_px = 0;                       // over every corner of every view
  std::vector<double> view_rms_px;         // one per view, in the order given
  std::vector<std::string> view_names;
  std::vector<Pose3> cam_from_board;       // one per view
  // Per view, each detected corner's reprojection through the result (same order as detected).
  std::vector<std::vector<Eigen::Vector2d>> reprojected;
  std::array<double, 9> std_dev{};         // fx, fy, cx, cy, k1, k2, p1, p2, k3
  double coverage = 0;                     // share of the grid's cells that hold a corner
  double tilt_spread_deg = 0;              // largest angle between two views' board normals
  nlohmann::json ToJson() const;           // the "residuals" object of calibration.json
};

// `views` all detected in images of width x height. Throws er::Error (not kInvalidArgument)
// naming what is missing when the views cannot determine the intrinsics.
IntrinsicsResult CalibrateIntrinsics(const std::vector<CalibrationView>& views, const BoardSpec& b,
                                     int width, int height, const IntrinsicsOptions& o);

// Share of a cols x rows grid over the image whose cells hold at least one of the pixels.
double GridCoverage(const std::vector<CalibrationView>& views, int width, int height, int cols, int rows);

}  // namespace er
