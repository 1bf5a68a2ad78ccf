#pragma once
// A BoardSpec as OpenCV's objects: the one place the board's description meets cv::aruco.
#include <opencv2/aruco/charuco.hpp>

#include "common/board_spec.h"

namespace er {

cv::Ptr<cv::aruco::Dictionary> ArucoDictionaryOf(const BoardSpec& b);
// The ChArUco board in metres (b.type must be kCharuco).
cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const BoardSpec& b);

}  // namespace er
