// The board description against OpenCV's own board: corner order, and the printed SVG against
// CharucoBoard::draw (pixels and detected corners).
#include <gtest/gtest.h>

#include <regex>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/atomic_file.h"
#include "common/board_spec.h"
#include "host/calibrate/board_cv.h"
#include "host/calibrate/board_detect.h"
#include "host/calibrate/board_svg.h"

namespace er {
namespace {

BoardSpec Charuco75() {
  BoardSpec b;
  EXPECT_TRUE(LoadBoardSpec(std::string(ER_SOURCE_DIR) + "/boards/charuco-7x5-30mm.json", b).ok());
  return b;
}

TEST(Board, CornersFollowOpenCVsChessboardCorners) {
  for (const BoardSpec& b : {Charuco75(), [] {
         BoardSpec c;
         c.squares_x = 9, c.squares_y = 7, c.square_mm = 20, c.marker_mm = 15;
         return c;
       }()}) {
    const cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharucoBoard(b);
    const std::vector<BoardCorner> corners = BoardCorners(b);
    ASSERT_EQ(corners.size(), board->chessboardCorners.size());
    for (std::size_t i = 0; i < corners.size(); ++i) {
      EXPECT_EQ(corners[i].id, static_cast<int>(i));
      const cv::Point3f& c = board->chessboardCorners[i];
      EXPECT_NEAR((corners[i].position - Vec3(c.x, c.y, c.z)).norm(), 0, 1e-6) << i;
    }
    EXPECT_EQ(static_cast<int>(board->ids.size()), b.marker_count());
  }
}

// Paints the SVG's rects (parsed back from the text) into an image of the board area.
cv::Mat RasteriseSvgBoard(const std::string& svg, const BoardSpec& b, const BoardDrawing& d, double px_per_mm) {
  cv::Mat img(static_cast<int>(std::lround(b.squares_y * b.square_mm * px_per_mm)),
              static_cast<int>(std::lround(b.squares_x * b.square_mm * px_per_mm)), CV_8U, cv::Scalar(255));
  const std::regex rect(
      "<rect x=\"([-0-9.e]+)\" y=\"([-0-9.e]+)\" width=\"([-0-9.e]+)\" height=\"([-0-9.e]+)\" fill=\"(#000|#fff)\"/>");
  int n = 0;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), rect); it != std::sregex_iterator(); ++it, ++n) {
    const double x = (std::stod((*it)[1]) - d.board_x_mm) * px_per_mm, y = (std::stod((*it)[2]) - d.board_y_mm) * px_per_mm;
    const double w = std::stod((*it)[3]) * px_per_mm, h = std::stod((*it)[4]) * px_per_mm;
    // A pixel is inside when its centre is.
    const cv::Rect r(cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y))),
                     cv::Point(static_cast<int>(std::lround(x + w)), static_cast<int>(std::lround(y + h))));
    img(r & cv::Rect(0, 0, img.cols, img.rows)).setTo((*it)[5] == "#000" ? 0 : 255);
  }
  EXPECT_EQ(n, static_cast<int>(d.rects.size()) + 1);  // + the white page
  return img;
}

TEST(Board, SvgMatchesOpenCVsDrawingAndIsDetected) {
  const BoardSpec b = Charuco75();
  const BoardDrawing d = DrawBoard(b);
  EXPECT_DOUBLE_EQ(d.page_w_mm, 297);  // 210 x 150 mm fits A4 landscape
  EXPECT_DOUBLE_EQ(d.page_h_mm, 210);
  const std::string svg = BoardSvg(b, d);
  EXPECT_NE(svg.find("width=\"297mm\""), std::string::npos);
  const double ppm = 14.0;  // 7 bit cells of 22/7 mm: 44 px each
  const cv::Mat mine = RasteriseSvgBoard(svg, b, d, ppm);
  const cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharucoBoard(b);
  cv::Mat theirs;
  board->draw(mine.size(), theirs, 0, 1);
  cv::Mat diff;
  cv::absdiff(mine, theirs, diff);
  const double mismatch = cv::countNonZero(diff > 128) / static_cast<double>(diff.total());
  // Only pixels on an edge may differ (OpenCV rounds the marker cells to whole pixels).
  EXPECT_LT(mismatch, 0.01) << "share of pixels that differ";

  // A white margin so the outer markers have a quiet zone, then OpenCV's detector on our print.
  cv::Mat page(mine.rows + 200, mine.cols + 200, CV_8U, cv::Scalar(255));
  mine.copyTo(page(cv::Rect(100, 100, mine.cols, mine.rows)));
  std::vector<std::vector<cv::Point2f>> mc;
  std::vector<int> mids;
  cv::aruco::detectMarkers(page, board->dictionary, mc, mids);
  EXPECT_EQ(static_cast<int>(mids.size()), b.marker_count());
  std::vector<cv::Point2f> cc;
  std::vector<int> cids;
  cv::aruco::interpolateCornersCharuco(mc, mids, page, board, cc, cids);
  ASSERT_EQ(static_cast<int>(cids.size()), b.corner_count());
  for (std::size_t i = 0; i < cids.size(); ++i) {
    const Vec3 p = BoardCornerPosition(b, cids[i]) * 1e3 * ppm;
    // OpenCV's pixel centres are integers: the corner at p sits at p - 0.5 in its coordinates.
    EXPECT_NEAR(cc[i].x, p.x() + 100 - 0.5, 0.5) << cids[i];
    EXPECT_NEAR(cc[i].y, p.y() + 100 - 0.5, 0.5) << cids[i];
  }
  // DetectBoard gives the same corners in the project's convention (pixel centres at i + 0.5),
  // sharp enough to tell a half-pixel slip at the OpenCV boundary.
  // Blurred as a lens would (a hard black/white step gives cornerSubPix no gradient to fit).
  cv::Mat soft;
  cv::GaussianBlur(page, soft, cv::Size(0, 0), 1.5);
  const BoardDetection det = DetectBoard(soft, b, 6);
  ASSERT_TRUE(det.usable()) << det.problem;
  ASSERT_EQ(static_cast<int>(det.ids.size()), b.corner_count());
  EXPECT_EQ(det.markers, b.marker_count());
  for (std::size_t i = 0; i < det.ids.size(); ++i) {
    const Vec3 p = BoardCornerPosition(b, det.ids[i]) * 1e3 * ppm + Vec3(100, 100, 0);
    EXPECT_NEAR(det.pixels[i].x(), p.x(), 0.15) << det.ids[i];
    EXPECT_NEAR(det.pixels[i].y(), p.y(), 0.15) << det.ids[i];
  }
}

TEST(Board, ChessboardSvgIsAChessboard) {
  BoardSpec b;
  ASSERT_TRUE(LoadBoardSpec(std::string(ER_SOURCE_DIR) + "/boards/chessboard-9x7-25mm.json", b).ok());
  const BoardDrawing d = DrawBoard(b);
  EXPECT_EQ(static_cast<int>(d.rects.size()), (b.squares_x * b.squares_y + 1) / 2);  // top-left black
  const cv::Mat img = RasteriseSvgBoard(BoardSvg(b, d), b, d, 8.0);
  cv::Mat page(img.rows + 160, img.cols + 160, CV_8U, cv::Scalar(255));
  img.copyTo(page(cv::Rect(80, 80, img.cols, img.rows)));
  std::vector<cv::Point2f> corners;
  ASSERT_TRUE(cv::findChessboardCornersSB(page, cv::Size(b.inner_x(), b.inner_y()), corners));
  EXPECT_EQ(static_cast<int>(corners.size()), b.corner_count());
  // DetectBoard's corners sit on the print's corners in the project's pixel convention (the
  // detector's order may start at either end of the board).
  cv::Mat soft;
  cv::GaussianBlur(page, soft, cv::Size(0, 0), 1.5);
  const BoardDetection det = DetectBoard(soft, b, 6);
  ASSERT_TRUE(det.usable()) << det.problem;
  ASSERT_EQ(static_cast<int>(det.ids.size()), b.corner_count());
  for (const Eigen::Vector2d& p : det.pixels) {
    const Eigen::Vector2d mm = (p - Eigen::Vector2d(80, 80)) / 8.0 / b.square_mm;  // in squares
    EXPECT_NEAR(mm.x() * b.square_mm * 8.0, std::round(mm.x()) * b.square_mm * 8.0, 0.15) << p.transpose();
    EXPECT_NEAR(mm.y() * b.square_mm * 8.0, std::round(mm.y()) * b.square_mm * 8.0, 0.15) << p.transpose();
  }
}

}  // namespace
}  // namespace er

namespace er {
namespace {

// The SVGs in boards/ are the generator's output for the JSON beside them (regenerate with
// etex calibrate --print-board boards/X.json --out boards/X.svg).
TEST(Board, RepoSvgsComeFromTheirBoardFiles) {
  for (const char* name : {"charuco-7x5-30mm", "chessboard-9x7-25mm"}) {
    const std::string stem = std::string(ER_SOURCE_DIR) + "/boards/" + name;
    BoardSpec b;
    ASSERT_TRUE(LoadBoardSpec(stem + ".json", b).ok());
    std::string svg;
    ASSERT_TRUE(ReadFile(stem + ".svg", svg).ok()) << stem;
    EXPECT_EQ(svg, BoardSvg(b, DrawBoard(b))) << name;
  }
}

}  // namespace
}  // namespace er

namespace er {
namespace {

// Only square rows 1 and 2 of the print visible: the markers there give corner row 1 alone.
TEST(Board, CornersOnOneRowAreRefused) {
  const BoardSpec b = Charuco75();
  const BoardDrawing d = DrawBoard(b);
  const double ppm = 14.0;
  const cv::Mat board = RasteriseSvgBoard(BoardSvg(b, d), b, d, ppm);
  cv::Mat page(board.rows + 200, board.cols + 200, CV_8U, cv::Scalar(255));
  const int sq = static_cast<int>(b.square_mm * ppm);
  board(cv::Rect(0, sq, board.cols, 2 * sq)).copyTo(page(cv::Rect(100, 100 + sq, board.cols, 2 * sq)));
  cv::GaussianBlur(page, page, cv::Size(0, 0), 1.5);
  const BoardDetection det = DetectBoard(page, b, 4);
  ASSERT_GE(det.ids.size(), 4u);
  for (int id : det.ids) EXPECT_EQ(id / b.inner_x(), 1) << id;
  EXPECT_NE(det.problem.find("one row or column"), std::string::npos) << det.problem;
}

}  // namespace
}  // namespace er
