#pragma once
// Board photos with known truth, made without the code under test: OpenCV draws the ChArUco
// board (CharucoBoard::draw at high resolution; a chessboard is drawn square by square), and every view is rendered through a known
// distorted camera by inverse mapping: for each output sample the true camera's ray
// (Intrinsics::Unproject, pixel centres at i + 0.5) meets the board plane at a known pose, which
// is looked up in the drawing. 2 x 2 samples per pixel, then blur and noise.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/camera_model.h"
#include "common/geometry.h"

namespace er::test {

struct SyntheticBoard {
  int squares_x = 7, squares_y = 5;
  double square_m = 0.030, marker_m = 0.022;
  int dictionary = 5;            // cv::aruco::DICT_5X5_100
  double px_per_mm = 10.0;       // resolution of the drawing the views sample
  double paper_margin_m = 0.015; // white paper around the board
  bool chessboard = false;       // a plain chessboard (top-left square black) instead of ChArUco
};

struct SyntheticSet {
  Intrinsics truth;
  std::vector<Pose3> cam_from_board;  // board frame as OpenCV 4.6's CharucoBoard (y down, z into the board)
  std::vector<cv::Mat> images;        // 8-bit grey
};

// A distorted lens of 1280 x 960.
Intrinsics TrueLens();
// `n` poses at varied tilts (25-40 deg about varied axes) spread over the image; `spread` < 1
// pulls the board centres towards the image centre (1: the outer boards are half off the image).
std::vector<Pose3> VariedPoses(const Intrinsics& k, const SyntheticBoard& b, int n, double spread = 1.0);
// `n` fronto-parallel poses (all board normals parallel) at several places.
std::vector<Pose3> ParallelPoses(const Intrinsics& k, const SyntheticBoard& b, int n);
SyntheticSet RenderViews(const Intrinsics& truth, const SyntheticBoard& b, const std::vector<Pose3>& poses,
                         double noise_sigma = 1.5, unsigned seed = 1);
// Writes images as view_NN.png into dir.
void WriteViews(const SyntheticSet& s, const std::string& dir);

}  // namespace er::test
