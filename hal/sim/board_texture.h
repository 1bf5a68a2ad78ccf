#pragma once
// The calibration board's printed pattern as a texture: drawn by OpenCV from the same
// description its detector reads (a ChArUco board by cv::aruco::CharucoBoard::draw, or a
// chessboard), sampled bilinearly in board coordinates.
#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "hal/sim/sim_board.h"

namespace er::hal::sim {

class BoardTexture {
 public:
  // `px_per_square` texture pixels across one square.
  static Status Create(const SimBoard& board, int px_per_square, std::unique_ptr<BoardTexture>& out);
  // Linear albedo at board point (x, y) metres (board frame); the white margin around the
  // pattern; -1 outside the board.
  float AlbedoAt(double x, double y) const;
  const SimBoard& board() const { return board_; }

 private:
  BoardTexture(SimBoard board, int width, int height, double px_m, std::vector<std::uint8_t> grey);
  SimBoard board_;
  int width_ = 0, height_ = 0;
  double px_m_ = 0;                 // texture pixel size, metres
  std::vector<std::uint8_t> grey_;  // 0 black, 255 white
};

}  // namespace er::hal::sim
