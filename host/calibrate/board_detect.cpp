#include "host/calibrate/board_detect.h"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>

#include "host/calibrate/board_cv.h"

namespace er {
namespace {

void DetectCharuco(const cv::Mat& grey, const BoardSpec& b, std::vector<cv::Point2f>& corners,
                   std::vector<int>& ids, int& markers) {
  const cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharucoBoard(b);
  const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids, params, rejected);
  // Markers the first pass missed, looked for where the board says they must be.
  cv::aruco::refineDetectedMarkers(grey, board, marker_corners, marker_ids, rejected);
  markers = static_cast<int>(marker_ids.size());
  if (marker_ids.empty()) return;
  // Without a camera matrix the corners come from local homographies, then cornerSubPix.
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids);
}

void DetectChessboard(const cv::Mat& grey, const BoardSpec& b, std::vector<cv::Point2f>& corners,
                      std::vector<int>& ids) {
  const int flags = cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY;
  if (!cv::findChessboardCornersSB(grey, cv::Size(b.inner_x(), b.inner_y()), corners, flags)) {
    corners.clear();
    return;
  }
  for (int i = 0; i < static_cast<int>(corners.size()); ++i) ids.push_back(i);
}

}  // namespace

BoardDetection DetectBoard(const cv::Mat& grey, const BoardSpec& b, int min_corners) {
  BoardDetection d;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  if (b.type == BoardSpec::Type::kCharuco) {
    DetectCharuco(grey, b, corners, ids, d.markers);
  } else {
    DetectChessboard(grey, b, corners, ids);
  }
  for (std::size_t i = 0; i < ids.size(); ++i) {
    d.ids.push_back(ids[i]);
    d.pixels.emplace_back(corners[i].x + 0.5, corners[i].y + 0.5);  // OpenCV -> pixel centres at i + 0.5
  }
  if (b.type == BoardSpec::Type::kCharuco && d.markers == 0) {
    d.problem = "no marker of the board found";
  } else if (b.type == BoardSpec::Type::kChessboard && d.ids.empty()) {
    d.problem = "chessboard not found";
  } else if (static_cast<int>(d.ids.size()) < min_corners) {
    d.problem = std::to_string(d.ids.size()) + " corners found, fewer than the " + std::to_string(min_corners) +
                " a view needs";
  }
  return d;
}

}  // namespace er
