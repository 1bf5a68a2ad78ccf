#include "common/board_spec.h"

#include <array>

#include "common/json_reader.h"

namespace er {
namespace {

struct DictionaryRow {
  ArucoDictionary id;
  const char* name;
  int size;
};
// Sizes from OpenCV's dictionary table (aruco/dictionary.hpp).
constexpr std::array<DictionaryRow, 21> kDictionaries{{
    {ArucoDictionary::k4x4_50, "DICT_4X4_50", 50},
    {ArucoDictionary::k4x4_100, "DICT_4X4_100", 100},
    {ArucoDictionary::k4x4_250, "DICT_4X4_250", 250},
    {ArucoDictionary::k4x4_1000, "DICT_4X4_1000", 1000},
    {ArucoDictionary::k5x5_50, "DICT_5X5_50", 50},
    {ArucoDictionary::k5x5_100, "DICT_5X5_100", 100},
    {ArucoDictionary::k5x5_250, "DICT_5X5_250", 250},
    {ArucoDictionary::k5x5_1000, "DICT_5X5_1000", 1000},
    {ArucoDictionary::k6x6_50, "DICT_6X6_50", 50},
    {ArucoDictionary::k6x6_100, "DICT_6X6_100", 100},
    {ArucoDictionary::k6x6_250, "DICT_6X6_250", 250},
    {ArucoDictionary::k6x6_1000, "DICT_6X6_1000", 1000},
    {ArucoDictionary::k7x7_50, "DICT_7X7_50", 50},
    {ArucoDictionary::k7x7_100, "DICT_7X7_100", 100},
    {ArucoDictionary::k7x7_250, "DICT_7X7_250", 250},
    {ArucoDictionary::k7x7_1000, "DICT_7X7_1000", 1000},
    {ArucoDictionary::kArucoOriginal, "DICT_ARUCO_ORIGINAL", 1024},
    {ArucoDictionary::kAprilTag16h5, "DICT_APRILTAG_16h5", 30},
    {ArucoDictionary::kAprilTag25h9, "DICT_APRILTAG_25h9", 35},
    {ArucoDictionary::kAprilTag36h10, "DICT_APRILTAG_36h10", 2320},
    {ArucoDictionary::kAprilTag36h11, "DICT_APRILTAG_36h11", 587},
}};

const DictionaryRow& Row(ArucoDictionary d) { return kDictionaries[static_cast<std::size_t>(d)]; }

void CheckInto(const BoardSpec& b, Problems& p, const std::string& root) {
  auto at = [&](const char* key) { return root + "." + key; };
  if (b.squares_x < 2) p.Add(at("squares_x"), "expected >= 2 squares, got " + std::to_string(b.squares_x));
  if (b.squares_y < 2) p.Add(at("squares_y"), "expected >= 2 squares, got " + std::to_string(b.squares_y));
  if (!(b.square_mm > 0)) p.Add(at("square_mm"), "expected a length > 0 mm");
  if (!(b.table_offset_mm >= 0)) p.Add(at("table_offset_mm"), "expected a length >= 0 mm");
  if (b.type != BoardSpec::Type::kCharuco) return;
  if (b.squares_y >= 2 && b.squares_y % 2 == 0)
    p.Add(at("squares_y"),
          "a ChArUco board needs an odd number of rows (got " + std::to_string(b.squares_y) +
              "): OpenCV 4.6 places the markers of even-row boards differently from other OpenCV "
              "versions, so a print would not be detected everywhere");
  if (!(b.marker_mm > 0) || !(b.marker_mm < b.square_mm))
    p.Add(at("marker_mm"), "expected 0 < marker_mm < square_mm");
  if (b.squares_x >= 2 && b.squares_y >= 2 && b.marker_count() > Row(b.dictionary).size)
    p.Add(at("dictionary"), std::string(Row(b.dictionary).name) + " holds " +
                                std::to_string(Row(b.dictionary).size) + " markers; the board needs " +
                                std::to_string(b.marker_count()));
}

}  // namespace

const char* ArucoDictionaryName(ArucoDictionary d) { return Row(d).name; }
int ArucoDictionarySize(ArucoDictionary d) { return Row(d).size; }

bool ParseArucoDictionary(const std::string& name, ArucoDictionary& out) {
  for (const DictionaryRow& r : kDictionaries) {
    if (name == r.name) {
      out = r.id;
      return true;
    }
  }
  return false;
}

std::vector<std::string> ArucoDictionaryNames() {
  std::vector<std::string> names;
  for (const DictionaryRow& r : kDictionaries) names.emplace_back(r.name);
  return names;
}

const char* BoardTypeName(BoardSpec::Type t) {
  return t == BoardSpec::Type::kCharuco ? "charuco" : "chessboard";
}

Status BoardSpec::Check() const {
  Problems p;
  CheckInto(*this, p, "$");
  return p.ToStatus("board");
}

Vec3 BoardCornerPosition(const BoardSpec& b, int id) {
  const int col = id % b.inner_x(), row = id / b.inner_x();
  return Vec3((col + 1) * b.square_m(), (row + 1) * b.square_m(), 0.0);
}

std::vector<BoardCorner> BoardCorners(const BoardSpec& b) {
  std::vector<BoardCorner> corners;
  for (int id = 0; id < b.corner_count(); ++id) corners.push_back({id, BoardCornerPosition(b, id)});
  return corners;
}

Status ParseBoardSpec(const nlohmann::json& j, BoardSpec& out, const std::string& source) {
  Problems p;
  BoardSpec b;
  JsonReader r(j, "$", p);
  const std::string type = r.Enum("type", "", {"charuco", "chessboard"}, true);
  b.type = type == "chessboard" ? BoardSpec::Type::kChessboard : BoardSpec::Type::kCharuco;
  b.squares_x = static_cast<int>(r.Integer("squares_x", b.squares_x, 2, 1000, true));
  b.squares_y = static_cast<int>(r.Integer("squares_y", b.squares_y, 2, 1000, true));
  b.square_mm = r.Number("square_mm", b.square_mm, 1e-3, 1e4, true);
  b.table_offset_mm = r.Number("table_offset_mm", b.table_offset_mm, 0, 1e4);
  if (b.type == BoardSpec::Type::kCharuco) {
    b.marker_mm = r.Number("marker_mm", b.marker_mm, 1e-3, 1e4, true);
    const std::string dict = r.Enum("dictionary", "", ArucoDictionaryNames(), true);
    if (!dict.empty()) ParseArucoDictionary(dict, b.dictionary);
  }
  r.Finish();
  if (p.empty()) CheckInto(b, p, "$");
  ER_RETURN_IF_ERROR(p.ToStatus(source));
  out = b;
  return Status::Ok();
}

Status LoadBoardSpec(const std::string& path, BoardSpec& out) {
  nlohmann::json j;
  ER_RETURN_IF_ERROR(ReadJsonFile(path, j));
  return ParseBoardSpec(j, out, path);
}

nlohmann::json BoardSpecToJson(const BoardSpec& b) {
  nlohmann::json j = {{"type", BoardTypeName(b.type)},
                      {"squares_x", b.squares_x},
                      {"squares_y", b.squares_y},
                      {"square_mm", b.square_mm}};
  if (b.type == BoardSpec::Type::kCharuco) {
    j["marker_mm"] = b.marker_mm;
    j["dictionary"] = ArucoDictionaryName(b.dictionary);
  }
  j["table_offset_mm"] = b.table_offset_mm;
  return j;
}

}  // namespace er
