#pragma once
// The calibration board the simulated rig can stand on its table: which pattern it carries
// (read from sim.board's "file" or its inline "spec", with the field names of common's board
// description), where it stands and at which tilts a person props it. The board turns with the
// table (it is fixed in the world frame).
//
// Board frame (OpenCV's): origin at the pattern's top-left outer corner, x along the squares_x
// squares, y along the squares_y squares (down the pattern as printed), z into the board; the
// pattern faces -z.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "common/rig_config.h"
#include "common/status.h"

namespace er::hal::sim {

struct SimBoardSpec {
  std::string type = "charuco";       // "charuco" | "chessboard"
  int squares_x = 7;                  // squares along x
  int squares_y = 5;                  // squares along y
  double square_mm = 20.0;
  double marker_mm = 15.0;            // charuco: the ArUco marker's side
  std::string dictionary = "DICT_5X5_100";  // charuco: an OpenCV predefined dictionary
  double table_offset_mm = 0.0;       // the board's foot line from the table axis, toward +y
};

struct SimBoard {
  SimBoardSpec spec;
  std::vector<double> tilts_deg;      // back from upright, one per calibration tilt
  double margin_mm = 10.0;            // the white border around the pattern
};

// sim.board as given (config.sim.board), its pattern read from `file` (relative paths from the
// working directory) or `spec`. Fails naming the bad field.
Status LoadSimBoard(const SimConfig::Board& board, SimBoard& out);
Status ParseSimBoardSpec(const nlohmann::json& j, const std::string& path, SimBoardSpec& out);

// Where the board stands at tilt `tilt_deg`: its foot (with the margin) on the table top along
// world x, centred, table_offset_mm toward +y, leaning back (toward +y) by the tilt, the pattern
// facing -y (the camera at table angle 0).
Pose3 WorldFromBoard(const SimBoard& board, double tilt_deg);
// The pattern's inner chessboard corners in the board frame (metres, z = 0), in OpenCV's order
// (x fastest): ChArUco corner ids, or findChessboardCorners' order for a chessboard.
std::vector<Vec3> BoardCorners(const SimBoardSpec& spec);

}  // namespace er::hal::sim
