#include "hal/sim/sim_board.h"

#include <cmath>

#include "common/json_reader.h"

namespace er::hal::sim {

Status ParseSimBoardSpec(const nlohmann::json& j, const std::string& path, SimBoardSpec& out) {
  Problems p;
  JsonReader r(j, path, p);
  SimBoardSpec s;
  s.type = r.Enum("type", s.type, {"charuco", "chessboard"}, true);
  s.squares_x = static_cast<int>(r.Integer("squares_x", s.squares_x, 2, 100, true));
  s.squares_y = static_cast<int>(r.Integer("squares_y", s.squares_y, 2, 100, true));
  s.square_mm = r.Number("square_mm", s.square_mm, 0.1, 1000, true);
  s.marker_mm = r.Number("marker_mm", s.marker_mm, 0.1, 1000);
  s.dictionary = r.String("dictionary", s.dictionary);
  s.table_offset_mm = r.Number("table_offset_mm", s.table_offset_mm, -1000, 1000);
  r.Finish();
  if (p.empty() && s.type == "charuco" && !(s.marker_mm < s.square_mm))
    p.Add(path + ".marker_mm", "must be smaller than square_mm");
  ER_RETURN_IF_ERROR(p.ToStatus(path));
  out = s;
  return Status::Ok();
}

Status LoadSimBoard(const SimConfig::Board& board, SimBoard& out) {
  SimBoard b;
  if (!board.file.empty()) {
    nlohmann::json j;
    ER_RETURN_IF_ERROR(ReadJsonFile(board.file, j).Prefixed("$.sim.board.file"));
    ER_RETURN_IF_ERROR(ParseSimBoardSpec(j, "$", b.spec).Prefixed(board.file));
  } else {
    ER_RETURN_IF_ERROR(ParseSimBoardSpec(board.spec, "$.sim.board.spec", b.spec));
  }
  b.tilts_deg = board.tilts_deg;
  b.margin_mm = board.margin_mm;
  out = b;
  return Status::Ok();
}

Pose3 WorldFromBoard(const SimBoard& board, double tilt_deg) {
  const SimBoardSpec& s = board.spec;
  const double t = tilt_deg * M_PI / 180.0;
  const double w = s.squares_x * s.square_mm * 1e-3, h = s.squares_y * s.square_mm * 1e-3;
  const double m = board.margin_mm * 1e-3;
  const Vec3 up(0, std::sin(t), std::cos(t));  // along the leaning board, foot to top
  const Vec3 x = Vec3::UnitX(), y = -up, z = x.cross(y);
  Pose3 pose = Pose3::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  const Vec3 foot(-0.5 * w, s.table_offset_mm * 1e-3, 0.0);  // the foot line, at the pattern's left
  pose.translation() = foot + (m + h) * up;
  return pose;
}

std::vector<Vec3> BoardCorners(const SimBoardSpec& spec) {
  std::vector<Vec3> out;
  const double sq = spec.square_mm * 1e-3;
  for (int j = 1; j < spec.squares_y; ++j)
    for (int i = 1; i < spec.squares_x; ++i) out.emplace_back(i * sq, j * sq, 0.0);
  return out;
}

}  // namespace er::hal::sim
