#include "common/board_spec.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace er {
namespace {

nlohmann::json Charuco() {
  return {{"type", "charuco"}, {"squares_x", 7}, {"squares_y", 5},   {"square_mm", 30},
          {"marker_mm", 22},   {"dictionary", "DICT_5X5_100"},      {"table_offset_mm", 12.5}};
}

std::string Parse(const nlohmann::json& j, BoardSpec& b) {
  const Status s = ParseBoardSpec(j, b, "board.json");
  return s.ok() ? "" : s.message();
}

TEST(BoardSpec, ReadsACharucoBoard) {
  BoardSpec b;
  ASSERT_EQ(Parse(Charuco(), b), "");
  EXPECT_EQ(b.type, BoardSpec::Type::kCharuco);
  EXPECT_EQ(b.squares_x, 7);
  EXPECT_EQ(b.squares_y, 5);
  EXPECT_DOUBLE_EQ(b.square_mm, 30);
  EXPECT_DOUBLE_EQ(b.marker_mm, 22);
  EXPECT_EQ(b.dictionary, ArucoDictionary::k5x5_100);
  EXPECT_DOUBLE_EQ(b.table_offset_mm, 12.5);
  EXPECT_EQ(b.corner_count(), 24);
  EXPECT_EQ(b.marker_count(), 17);
}

TEST(BoardSpec, RoundTripsThroughJson) {
  BoardSpec b;
  ASSERT_EQ(Parse(Charuco(), b), "");
  BoardSpec c;
  ASSERT_EQ(Parse(BoardSpecToJson(b), c), "");
  EXPECT_EQ(BoardSpecToJson(c), BoardSpecToJson(b));
  nlohmann::json chess = {{"type", "chessboard"}, {"squares_x", 9}, {"squares_y", 7}, {"square_mm", 25}};
  ASSERT_EQ(Parse(chess, b), "");
  EXPECT_EQ(b.type, BoardSpec::Type::kChessboard);
  ASSERT_EQ(Parse(BoardSpecToJson(b), c), "");
  EXPECT_EQ(c.squares_x, 9);
}

TEST(BoardSpec, NamesTheFileAndThePathOfABadKey) {
  BoardSpec b;
  nlohmann::json j = Charuco();
  j["colour"] = "red";
  std::string m = Parse(j, b);
  EXPECT_NE(m.find("board.json"), std::string::npos) << m;
  EXPECT_NE(m.find("$.colour"), std::string::npos) << m;
  j = Charuco();
  j["square_mm"] = "thirty";
  m = Parse(j, b);
  EXPECT_NE(m.find("$.square_mm"), std::string::npos) << m;
  j = Charuco();
  j["dictionary"] = "DICT_9X9_7";
  m = Parse(j, b);
  EXPECT_NE(m.find("$.dictionary"), std::string::npos) << m;
  j = Charuco();
  j.erase("marker_mm");
  m = Parse(j, b);
  EXPECT_NE(m.find("$.marker_mm"), std::string::npos) << m;
}

TEST(BoardSpec, RefusesACharucoBoardWithAnEvenNumberOfRows) {
  BoardSpec b;
  nlohmann::json j = Charuco();
  j["squares_y"] = 6;
  const std::string m = Parse(j, b);
  EXPECT_NE(m.find("$.squares_y"), std::string::npos) << m;
  EXPECT_NE(m.find("odd"), std::string::npos) << m;
  // A chessboard has no markers: any row count will do.
  j = {{"type", "chessboard"}, {"squares_x", 9}, {"squares_y", 6}, {"square_mm", 25}};
  EXPECT_EQ(Parse(j, b), "");
}

TEST(BoardSpec, RefusesMarkersThatDoNotFit) {
  BoardSpec b;
  nlohmann::json j = Charuco();
  j["marker_mm"] = 30;
  EXPECT_NE(Parse(j, b).find("$.marker_mm"), std::string::npos);
  j = Charuco();
  j["dictionary"] = "DICT_4X4_50";
  j["squares_x"] = 11;
  j["squares_y"] = 11;  // 60 markers
  const std::string m = Parse(j, b);
  EXPECT_NE(m.find("$.dictionary"), std::string::npos) << m;
  EXPECT_NE(m.find("60"), std::string::npos) << m;
}

TEST(BoardSpec, CornersAreInnerCornersRowByRowFromTheTop) {
  BoardSpec b;
  ASSERT_EQ(Parse(Charuco(), b), "");
  const std::vector<BoardCorner> c = BoardCorners(b);
  ASSERT_EQ(c.size(), 24u);
  EXPECT_EQ(c[0].id, 0);
  EXPECT_NEAR((c[0].position - Vec3(0.03, 0.03, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((c[5].position - Vec3(0.18, 0.03, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((c[6].position - Vec3(0.03, 0.06, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((c[23].position - Vec3(0.18, 0.12, 0)).norm(), 0, 1e-12);
}

TEST(BoardSpec, LoadNamesAMissingFile) {
  BoardSpec b;
  const Status s = LoadBoardSpec("/nonexistent/board.json", b);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent/board.json"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace er
