#include "host/calibrate/board_detect.h"

#include <algorithm>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "host/calibrate/board_cv.h"

namespace er {
namespace {

void DetectCharuco(const cv::Mat& grey, const BoardSpec& b, std::vector<cv::Point2f>& corners,
                   std::vector<int>& ids, int& markers, std::vector<cv::Point2f>& marker_points) {
  const cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharucoBoard(b);
  const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids, params, rejected);
  // Markers the first pass missed, looked for where the board says they must be.
  cv::aruco::refineDetectedMarkers(grey, board, marker_corners, marker_ids, rejected);
  markers = static_cast<int>(marker_ids.size());
  for (const std::vector<cv::Point2f>& m : marker_corners) marker_points.insert(marker_points.end(), m.begin(), m.end());
  if (marker_ids.empty()) return;
  // Without a camera matrix the corners come from local homographies, then cornerSubPix.
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids);
}

// Both detectors' corners end with cornerSubPix itself: OpenCV 4.6's interpolateCornersCharuco
// returns corners half a pixel off cornerSubPix's convention (opencv_contrib#3024 added the
// shift, opencv#25539 reverts it), so only cornerSubPix's own output has one convention (pixel
// centres at integers) in every version. Each corner's window is as large as it can be (more
// gradient, less noise) without reaching a marker corner or another board corner: the square
// window of half-size h holds a point at (dx, dy) when both |dx|, |dy| <= h.
void RefineCorners(const cv::Mat& grey, const std::vector<cv::Point2f>& obstacles,
                   std::vector<cv::Point2f>& corners) {
  for (std::size_t i = 0; i < corners.size(); ++i) {
    double reach = 15.0;
    auto keep_out = [&](const cv::Point2f& q) {
      reach = std::min(reach, std::max(std::abs(q.x - corners[i].x), std::abs(q.y - corners[i].y)) - 1.0);
    };
    for (std::size_t j = 0; j < corners.size(); ++j)
      if (j != i) keep_out(corners[j]);
    for (const cv::Point2f& q : obstacles) keep_out(q);
    const int half = std::max(2, static_cast<int>(reach));
    std::vector<cv::Point2f> one{corners[i]};
    cv::cornerSubPix(grey, one, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-4));
    corners[i] = one[0];
  }
}

void DetectChessboard(const cv::Mat& grey, const BoardSpec& b, std::vector<cv::Point2f>& corners,
                      std::vector<int>& ids) {
  const int flags = cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY;
  if (!cv::findChessboardCornersSB(grey, cv::Size(b.inner_x(), b.inner_y()), corners, flags)) {
    corners.clear();
    return;
  }
  for (int i = 0; i < static_cast<int>(corners.size()); ++i) ids.push_back(i);
}

// Corners all in one board row or one board column determine no plane.
bool OnOneLine(const std::vector<int>& ids, const BoardSpec& b) {
  bool one_row = true, one_col = true;
  for (int id : ids) {
    one_row = one_row && id / b.inner_x() == ids.front() / b.inner_x();
    one_col = one_col && id % b.inner_x() == ids.front() % b.inner_x();
  }
  return one_row || one_col;
}

}  // namespace

BoardDetection DetectBoard(const cv::Mat& grey, const BoardSpec& b, int min_corners) {
  BoardDetection d;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  std::vector<cv::Point2f> marker_points;
  if (b.type == BoardSpec::Type::kCharuco) {
    DetectCharuco(grey, b, corners, ids, d.markers, marker_points);
  } else {
    DetectChessboard(grey, b, corners, ids);
  }
  RefineCorners(grey, marker_points, corners);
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
  } else if (OnOneLine(d.ids, b)) {
    d.problem = "the corners found lie on one row or column of the board (no homography from a line)";
  }
  return d;
}

}  // namespace er
