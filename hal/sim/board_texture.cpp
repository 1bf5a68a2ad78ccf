#ifdef ER_HAVE_EMBREE
#include "hal/sim/board_texture.h"

#include <algorithm>
#include <cmath>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core.hpp>

namespace er::hal::sim {
namespace {

// Printed ink and paper as linear albedo.
constexpr float kBlack = 0.03f;
constexpr float kWhite = 0.80f;

Status Dictionary(const std::string& name, cv::Ptr<cv::aruco::Dictionary>& out) {
  static const std::pair<const char*, cv::aruco::PREDEFINED_DICTIONARY_NAME> kNames[] = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},   {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250}, {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100}, {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},   {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250}, {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100}, {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
  };
  for (const auto& [n, id] : kNames) {
    if (name == n) {
      out = cv::aruco::getPredefinedDictionary(id);
      return Status::Ok();
    }
  }
  return {Code::kInvalidArgument, "board dictionary " + name + ": not an OpenCV predefined dictionary (DICT_4X4_50 .. DICT_7X7_250)"};
}

}  // namespace

Status BoardTexture::Create(const SimBoard& board, int px_per_square, std::unique_ptr<BoardTexture>& out) {
  const SimBoardSpec& s = board.spec;
  const int w = s.squares_x * px_per_square, h = s.squares_y * px_per_square;
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(255));
  if (s.type == "charuco") {
    cv::Ptr<cv::aruco::Dictionary> dict;
    ER_RETURN_IF_ERROR(Dictionary(s.dictionary, dict).Prefixed("sim.board"));
    const int markers = s.squares_x * s.squares_y / 2;
    if (markers > dict->bytesList.rows)
      return {Code::kInvalidArgument, "sim.board: " + std::to_string(markers) + " markers, dictionary " +
                                          s.dictionary + " has " + std::to_string(dict->bytesList.rows)};
    cv::Ptr<cv::aruco::CharucoBoard> cb = cv::aruco::CharucoBoard::create(
        s.squares_x, s.squares_y, static_cast<float>(s.square_mm * 1e-3), static_cast<float>(s.marker_mm * 1e-3), dict);
    cb->draw(cv::Size(w, h), img, 0, 1);
  } else {
    // OpenCV's chessboard convention: the top-left square is black.
    for (int j = 0; j < s.squares_y; ++j)
      for (int i = 0; i < s.squares_x; ++i)
        if ((i + j) % 2 == 0)
          img(cv::Rect(i * px_per_square, j * px_per_square, px_per_square, px_per_square)).setTo(0);
  }
  std::vector<std::uint8_t> grey(img.begin<std::uint8_t>(), img.end<std::uint8_t>());
  out.reset(new BoardTexture(board, w, h, s.square_mm * 1e-3 / px_per_square, std::move(grey)));
  return Status::Ok();
}

BoardTexture::BoardTexture(SimBoard board, int width, int height, double px_m, std::vector<std::uint8_t> grey)
    : board_(std::move(board)), width_(width), height_(height), px_m_(px_m), grey_(std::move(grey)) {}

float BoardTexture::AlbedoAt(double x, double y) const {
  const double m = board_.margin_mm * 1e-3;
  const double w = width_ * px_m_, h = height_ * px_m_;
  if (x < -m || y < -m || x > w + m || y > h + m) return -1.0f;
  if (x < 0 || y < 0 || x > w || y > h) return kWhite;
  // Texel (i, j) covers [i, i + 1) px: its centre is at i + 0.5.
  const double fx = std::clamp(x / px_m_ - 0.5, 0.0, width_ - 1.0);
  const double fy = std::clamp(y / px_m_ - 0.5, 0.0, height_ - 1.0);
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, width_ - 1), y1 = std::min(y0 + 1, height_ - 1);
  const double ax = fx - x0, ay = fy - y0;
  auto g = [&](int i, int j) { return grey_[static_cast<std::size_t>(j) * width_ + i] / 255.0; };
  const double v = (1 - ay) * ((1 - ax) * g(x0, y0) + ax * g(x1, y0)) + ay * ((1 - ax) * g(x0, y1) + ax * g(x1, y1));
  return static_cast<float>(kBlack + (kWhite - kBlack) * v);
}

}  // namespace er::hal::sim
#endif  // ER_HAVE_EMBREE
