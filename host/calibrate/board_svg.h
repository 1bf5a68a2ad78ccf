#pragma once
// The printable picture of a board, at true scale (millimetres), from the same BoardSpec the
// detector reads. The layout comes from OpenCV's own board object (marker places and ids) and
// the marker bits from its dictionary, so a print is what the detector looks for.
#include <string>
#include <vector>

#include "common/board_spec.h"

namespace er {

// An axis-aligned filled rectangle on the page, millimetres, y down from the page's top edge.
struct BoardRect {
  double x_mm = 0, y_mm = 0, w_mm = 0, h_mm = 0;
  bool black = true;
};

// The page: white, then every rect painted in order (a later rect covers an earlier one).
struct BoardDrawing {
  double page_w_mm = 0, page_h_mm = 0;
  double board_x_mm = 0, board_y_mm = 0;  // the board's top-left outer corner on the page
  std::vector<BoardRect> rects;
};

// The board centred on an A4 page (landscape when it fits better), or on a page of the board
// plus `margin_mm` all round when it is larger than A4.
BoardDrawing DrawBoard(const BoardSpec& b, double margin_mm = 10.0);
// The SVG document of the drawing (width/height in mm, viewBox in mm), with a caption that
// describes the board and says to print at 100 %.
std::string BoardSvg(const BoardSpec& b, const BoardDrawing& d);

}  // namespace er
