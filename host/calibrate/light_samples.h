#pragma once
// Samples of a light's shading on the calibration board's white paper, for FitLightPosition.
// The board's printed pattern is known (drawn by OpenCV from the board file, as printed and as
// detected), so pixels that see only white paper have one albedo; each such pixel of a
// lasers-off frame, linearised, with the board point it sees and the board's normal, in the
// table frame, is one sample. Codes are linearised through the camera's photometry (its
// response, white balance and vignetting; the identity reads them as sRGB).
#include <vector>

#include <opencv2/core.hpp>

#include "common/board_spec.h"
#include "common/camera_model.h"
#include "common/geometry.h"
#include "common/photometry.h"
#include "common/status.h"

namespace er {

struct LightSampleOptions {
  int stride_px = 2;              // every stride-th pixel across and down the board's image
  // How many pixel footprints (beyond the half-diagonal of the pixel itself) a sampled pixel's
  // board point keeps from any ink: lens blur, demosaicing and the pose's error.
  double ink_margin_px = 0.8;
  int max_level = 250;            // a channel at or above this 8-bit level may be clipped: left out
  double texels_per_mm = 4;       // resolution of the drawn pattern the distances are taken on
  Status Check() const;
};

struct ShadingSample {
  Vec3 point_table;               // the board point the pixel sees
  Vec3 normal_table;              // the board's printed face's normal, towards the camera side
  double value = 0;               // linear intensity, the mean of the three channels
};

// The printed pattern as the distance from each board point to the nearest ink (black square,
// marker bit, or the pattern's edge: the paper beyond it is not part of the board file).
class WhitePaper {
 public:
  WhitePaper(const BoardSpec& b, double texels_per_mm);
  // Board frame (metres); 0 on ink and off the pattern.
  double InkDistanceM(double x, double y) const;

 private:
  cv::Mat dist_m_;                // CV_32F, one texel per 1 / texels_per_mm
  double texels_per_m_ = 0;
};

// Samples one lasers-off colour frame (8-bit BGR) whose board pose is cam_from_board.
class ShadingSampler {
 public:
  ShadingSampler(const BoardSpec& b, const Intrinsics& k, const Photometry& photometry, const LightSampleOptions& o);
  std::vector<ShadingSample> Sample(const cv::Mat& bgr, const Pose3& cam_from_board, const Pose3& table_from_cam) const;

 private:
  BoardSpec board_;
  Intrinsics k_;
  LightSampleOptions o_;
  WhitePaper paper_;
  std::vector<Eigen::Vector3f> rays_;  // each pixel centre's ray (z = 1), row-major
  Photometry photometry_;
  double linear_[3][256];              // 8-bit code -> linear, over the channel's gain (RGB)
};

}  // namespace er
