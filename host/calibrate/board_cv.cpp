#include "host/calibrate/board_cv.h"

namespace er {

cv::Ptr<cv::aruco::Dictionary> ArucoDictionaryOf(const BoardSpec& b) {
  // ArucoDictionary lists OpenCV's names in OpenCV's order, so the value converts directly.
  return cv::aruco::getPredefinedDictionary(
      static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(static_cast<int>(b.dictionary)));
}

cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const BoardSpec& b) {
  return cv::aruco::CharucoBoard::create(b.squares_x, b.squares_y, static_cast<float>(b.square_m()),
                                         static_cast<float>(b.marker_mm * 1e-3), ArucoDictionaryOf(b));
}

}  // namespace er
