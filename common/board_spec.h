#pragma once
// A calibration board as data: the one description that is printed (etex calibrate
// --print-board) and detected (etex calibrate), so the two cannot drift apart. The file format,
// key by key, is in docs/calibration.md; boards/ holds printable examples.
//
// Board frame (OpenCV 4.6's CharucoBoard objPoints): origin at the board's top-left outer corner
// as printed, x to the right along the squares_x squares, y down the page along the squares_y
// squares, z into the board (behind the printed face); metres. Inner corner (col, row) sits at
// ((col + 1) s, (row + 1) s, 0) with id row * (squares_x - 1) + col, row 0 the top row: the order
// of CharucoBoard::chessboardCorners. The top-left square is black; markers fill the white ones.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "common/status.h"

namespace er {

// OpenCV's predefined ArUco dictionaries, in the order (and so with the values) of
// cv::aruco::PREDEFINED_DICTIONARY_NAME, which common/ cannot include.
enum class ArucoDictionary {
  k4x4_50, k4x4_100, k4x4_250, k4x4_1000,
  k5x5_50, k5x5_100, k5x5_250, k5x5_1000,
  k6x6_50, k6x6_100, k6x6_250, k6x6_1000,
  k7x7_50, k7x7_100, k7x7_250, k7x7_1000,
  kArucoOriginal, kAprilTag16h5, kAprilTag25h9, kAprilTag36h10, kAprilTag36h11,
};
// "DICT_5X5_100" etc. (OpenCV's names).
const char* ArucoDictionaryName(ArucoDictionary d);
// false when `name` is not one of OpenCV's names.
bool ParseArucoDictionary(const std::string& name, ArucoDictionary& out);
// How many markers the dictionary holds.
int ArucoDictionarySize(ArucoDictionary d);
// All names, for messages.
std::vector<std::string> ArucoDictionaryNames();

struct BoardSpec {
  enum class Type { kCharuco, kChessboard };
  Type type = Type::kCharuco;
  int squares_x = 7;             // squares across (the board's x)
  // squares down (the board's y). ChArUco: odd, since OpenCV 4.6 lays out boards with an even
  // number of rows differently from earlier and later versions (a print would not match).
  int squares_y = 5;
  double square_mm = 30.0;       // side of one chessboard square
  double marker_mm = 22.0;       // ChArUco: side of a marker (inside a white square); unused otherwise
  ArucoDictionary dictionary = ArucoDictionary::k5x5_100;  // ChArUco only
  // Height of the lowest row of inner corners (row inner_y() - 1) above the table surface when
  // the board stands on the table for the rig sweep (measured vertically): puts the table
  // frame's origin on the surface. 0 when unknown (the origin is then at that row's height).
  double table_offset_mm = 0.0;

  // Problems with the board itself, each with its JSON key; ok when it can be printed and found.
  Status Check() const;

  int inner_x() const { return squares_x - 1; }
  int inner_y() const { return squares_y - 1; }
  int corner_count() const { return inner_x() * inner_y(); }
  int marker_count() const { return squares_x * squares_y / 2; }  // the white squares
  double square_m() const { return square_mm * 1e-3; }
};

const char* BoardTypeName(BoardSpec::Type t);  // "charuco" | "chessboard"

// One inner corner of the board: its id and where it is in the board frame (metres).
struct BoardCorner {
  int id = 0;
  Vec3 position = Vec3::Zero();
};
// Every inner corner in id order (see the board frame above).
std::vector<BoardCorner> BoardCorners(const BoardSpec& b);
Vec3 BoardCornerPosition(const BoardSpec& b, int id);

// Reads and checks a board file; errors name the file and the JSON path ("$.squares_y").
Status LoadBoardSpec(const std::string& path, BoardSpec& out);
Status ParseBoardSpec(const nlohmann::json& j, BoardSpec& out, const std::string& source);
nlohmann::json BoardSpecToJson(const BoardSpec& b);

}  // namespace er
