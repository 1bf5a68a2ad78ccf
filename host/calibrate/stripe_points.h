#pragma once
// The laser stripe on the board at one sweep stop: the sub-pixel peak of (laser on - laser off)
// along every image row (a vertical stripe) or column (a horizontal one), each peak's ray
// intersected with the board's plane, kept when it lands on the board.
// The peak is the line-laser scanner's own (common/stripe_peak.h).
#include <vector>

#include <opencv2/core.hpp>

#include "common/board_spec.h"
#include "common/camera_model.h"
#include "common/geometry.h"
#include "common/stripe_peak.h"

namespace er {

struct StripeOptions {
  bool vertical = true;         // true: one peak per image row; false: one per column
  double threshold = 20.0;      // least on - off difference (0-255) of a peak
  int window = 3;               // pixels either side of the maximum in the centre of mass
  double board_margin_mm = 0.0; // keep points this far inside the board's edge (0: the whole board)
};

// `on`, `off`: 8-bit, 1 or 3 channels, the same size as `k`. Points in the camera frame.
std::vector<Vec3> StripePointsOnBoard(const cv::Mat& on, const cv::Mat& off, const Intrinsics& k,
                                      const Pose3& cam_from_board, const BoardSpec& b, const StripeOptions& o);

}  // namespace er
