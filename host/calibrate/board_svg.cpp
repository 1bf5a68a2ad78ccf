#include "host/calibrate/board_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "host/calibrate/board_cv.h"

namespace er {
namespace {

constexpr double kA4LongMm = 297.0, kA4ShortMm = 210.0;

// The page the board fits on: A4 (the orientation with more room), else board + margins.
void ChoosePage(double w, double h, double margin, BoardDrawing& d) {
  const bool landscape = w >= h;
  const double pw = landscape ? kA4LongMm : kA4ShortMm, ph = landscape ? kA4ShortMm : kA4LongMm;
  if (w + 2 * margin <= pw && h + 2 * margin <= ph) {
    d.page_w_mm = pw;
    d.page_h_mm = ph;
  } else {
    d.page_w_mm = w + 2 * margin;
    d.page_h_mm = h + 2 * margin;
  }
  d.board_x_mm = (d.page_w_mm - w) / 2;
  d.board_y_mm = (d.page_h_mm - h) / 2;
}

// One marker with a one-cell black border: a black square, then a white rect per run of 1-bits
// in each row of its bit grid (OpenCV: 1 is white).
void DrawMarker(const cv::Mat& bits, double x0, double y0, double side, std::vector<BoardRect>& out) {
  const int n = bits.rows;
  const double cell = side / (n + 2);
  out.push_back({x0, y0, side, side, true});
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n;) {
      if (!bits.at<uchar>(r, c)) {
        ++c;
        continue;
      }
      int end = c;
      while (end < n && bits.at<uchar>(r, end)) ++end;
      out.push_back({x0 + (c + 1) * cell, y0 + (r + 1) * cell, (end - c) * cell, cell, false});
      c = end;
    }
  }
}

}  // namespace

BoardDrawing DrawBoard(const BoardSpec& b, double margin_mm) {
  BoardDrawing d;
  const double s = b.square_mm;
  ChoosePage(b.squares_x * s, b.squares_y * s, margin_mm, d);
  // Which squares hold a marker: from OpenCV's board, so the print follows its layout.
  std::vector<char> white(static_cast<std::size_t>(b.squares_x * b.squares_y), 0);
  cv::Ptr<cv::aruco::CharucoBoard> board;
  if (b.type == BoardSpec::Type::kCharuco) {
    board = MakeCharucoBoard(b);
    for (const std::vector<cv::Point3f>& m : board->objPoints) {
      const cv::Point3f c = (m[0] + m[2]) * 0.5f;
      const int sx = static_cast<int>(std::floor(c.x * 1e3 / s)), sy = static_cast<int>(std::floor(c.y * 1e3 / s));
      white[static_cast<std::size_t>(sy * b.squares_x + sx)] = 1;
    }
  } else {
    for (int y = 0; y < b.squares_y; ++y)
      for (int x = 0; x < b.squares_x; ++x) white[static_cast<std::size_t>(y * b.squares_x + x)] = (x + y) % 2;
  }
  for (int y = 0; y < b.squares_y; ++y)
    for (int x = 0; x < b.squares_x; ++x)
      if (!white[static_cast<std::size_t>(y * b.squares_x + x)])
        d.rects.push_back({d.board_x_mm + x * s, d.board_y_mm + y * s, s, s, true});
  if (!board) return d;
  const cv::Ptr<cv::aruco::Dictionary>& dict = board->dictionary;
  for (std::size_t i = 0; i < board->ids.size(); ++i) {
    const cv::Mat bits =
        cv::aruco::Dictionary::getBitsFromByteList(dict->bytesList.rowRange(board->ids[i], board->ids[i] + 1),
                                                   dict->markerSize);
    const cv::Point3f tl = board->objPoints[i][0];  // objPoints run y down: corner 0 is top-left
    DrawMarker(bits, d.board_x_mm + tl.x * 1e3, d.board_y_mm + tl.y * 1e3, b.marker_mm, d.rects);
  }
  return d;
}

std::string BoardSvg(const BoardSpec& b, const BoardDrawing& d) {
  std::string svg;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%gmm\" height=\"%gmm\" viewBox=\"0 0 %g %g\" "
                "shape-rendering=\"crispEdges\">\n",
                d.page_w_mm, d.page_h_mm, d.page_w_mm, d.page_h_mm);
  svg += buf;
  std::snprintf(buf, sizeof buf, "<rect x=\"0\" y=\"0\" width=\"%g\" height=\"%g\" fill=\"#fff\"/>\n", d.page_w_mm,
                d.page_h_mm);
  svg += buf;
  for (const BoardRect& r : d.rects) {
    std::snprintf(buf, sizeof buf, "<rect x=\"%.4f\" y=\"%.4f\" width=\"%.4f\" height=\"%.4f\" fill=\"%s\"/>\n",
                  r.x_mm, r.y_mm, r.w_mm, r.h_mm, r.black ? "#000" : "#fff");
    svg += buf;
  }
  std::string what = std::string(BoardTypeName(b.type)) + " " + std::to_string(b.squares_x) + " x " +
                     std::to_string(b.squares_y) + " squares of ";
  std::snprintf(buf, sizeof buf, "%g mm", b.square_mm);
  what += buf;
  if (b.type == BoardSpec::Type::kCharuco) {
    std::snprintf(buf, sizeof buf, ", markers %g mm, %s", b.marker_mm, ArucoDictionaryName(b.dictionary));
    what += buf;
  }
  what += ". Print at 100 % (no fit to page); check one square with a ruler.";
  const double text_y = std::min(d.page_h_mm - 3.0, d.board_y_mm + b.squares_y * b.square_mm + 6.0);
  std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"%g\" font-family=\"sans-serif\" font-size=\"3.5\" fill=\"#000\">",
                d.board_x_mm, text_y);
  svg += buf;
  svg += what + "</text>\n</svg>\n";
  return svg;
}

}  // namespace er
