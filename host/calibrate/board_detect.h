#pragma once
// Finds a board's inner corners in one image: ChArUco by its markers (detectMarkers,
// refineDetectedMarkers, interpolateCornersCharuco), a chessboard by findChessboardCornersSB,
// both finished by cornerSubPix. Pixels follow the project's convention (pixel centres at
// i + 0.5).
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "common/board_spec.h"

namespace er {

struct BoardDetection {
  std::vector<int> ids;                   // BoardCorners ids (chessboard: the detector's order)
  std::vector<Eigen::Vector2d> pixels;    // one per id
  int markers = 0;                        // ChArUco markers found
  std::string problem;                    // why the view cannot be used; empty when it can
  bool usable() const { return problem.empty(); }
};

// `grey` is 8-bit single channel. A view with fewer than `min_corners` corners gets a problem.
BoardDetection DetectBoard(const cv::Mat& grey, const BoardSpec& b, int min_corners);

}  // namespace er
