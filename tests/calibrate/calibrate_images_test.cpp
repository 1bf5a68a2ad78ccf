// etex calibrate --images against synthetic board photos of a known distorted lens.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "common/board_spec.h"
#include "common/geometry.h"
#include "host/calibrate/calibrate_images.h"
#include "host/calibrate/sweep_truth.h"
#include "synthetic_views.h"

namespace er {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/er_calib_XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

// 20 varied views of the dense board through TrueLens(), rendered once per process.
// A denser board than the repo's 7 x 5: 80 corners a view instead of 24. With the 7 x 5 board
// the same 20 views fit to 0.07 px RMS but leave the lens 0.37 px (median) off over the whole
// image: too few corners to pin the distortion to 0.1 px, however sharp each one is.
test::SyntheticBoard DenseBoard() {
  test::SyntheticBoard b;
  b.squares_x = 11;
  b.squares_y = 9;
  b.square_m = 0.020;
  b.marker_m = 0.015;
  return b;
}
BoardSpec DenseSpec() {
  BoardSpec s;
  s.squares_x = 11;
  s.squares_y = 9;
  s.square_mm = 20;
  s.marker_mm = 15;
  return s;
}

const test::SyntheticSet& Varied() {
  static const test::SyntheticSet s = [] {
    const test::SyntheticBoard b = DenseBoard();
    return test::RenderViews(test::TrueLens(), b, test::VariedPoses(test::TrueLens(), b, 20));
  }();
  return s;
}

TEST(CalibrateImages, RecoversTheTrueLens) {
  TempDir dir;
  test::WriteViews(Varied(), dir.path);
  const ImagesCalibration c = CalibrateFromImages(dir.path, DenseSpec(), IntrinsicsOptions{});
  if (const char* keep = std::getenv("ER_CALIB_KEEP")) {
    WriteImagesCalibration(std::string(keep) + "/calibration.json", c);
    test::WriteViews(Varied(), keep);
  }
  const Intrinsics t = test::TrueLens(), &e = c.intrinsics.camera;
  EXPECT_TRUE(c.left_out.empty()) << c.left_out.front().image << ": " << c.left_out.front().reason;
  EXPECT_EQ(c.intrinsics.view_names.size(), 20u);
  EXPECT_NEAR(e.fx / t.fx, 1.0, 0.002) << e.fx;
  EXPECT_NEAR(e.fy / t.fy, 1.0, 0.002) << e.fy;
  EXPECT_NEAR(e.cx, t.cx, 1.0);
  EXPECT_NEAR(e.cy, t.cy, 1.0);
  EXPECT_LE(c.intrinsics.rms_px, 0.25);
  EXPECT_GE(c.intrinsics.coverage, 0.80);
  const LensError le = CompareLenses(t, e);
  EXPECT_LE(le.median_px, 0.1);
  EXPECT_LE(le.p95_px, 0.3);
  std::printf("fx %.3f (%.3f) fy %.3f (%.3f) cx %.3f (%.3f) cy %.3f (%.3f) k1 %.4f k2 %.4f k3 %.4f rms %.4f px "
              "coverage %.3f tilt spread %.1f deg; lens error median %.4f p95 %.4f px; std fx %.3f cx %.3f cy %.3f\n",
              e.fx, t.fx, e.fy, t.fy, e.cx, t.cx, e.cy, t.cy, e.k1, e.k2, e.k3, c.intrinsics.rms_px,
              c.intrinsics.coverage, c.intrinsics.tilt_spread_deg, le.median_px, le.p95_px, c.intrinsics.std_dev[0], c.intrinsics.std_dev[2], c.intrinsics.std_dev[3]);
  // The per-view errors and standard deviations are there, one per view and intrinsic.
  const nlohmann::json j = c.ToJson();
  EXPECT_EQ(j["residuals"]["views"].size(), 20u);
  EXPECT_GT(j["residuals"]["intrinsics_std_dev"]["fx"].get<double>(), 0);
  EXPECT_FALSE(j["camera"].contains("cam_from_table"));
  Intrinsics back;
  ASSERT_TRUE(IntrinsicsFromJson(j["camera"]["intrinsics"], back, "$.camera.intrinsics").ok());
  EXPECT_DOUBLE_EQ(back.fx, e.fx);
  EXPECT_DOUBLE_EQ(back.k1, e.k1);
}

TEST(CalibrateImages, LeavesOutAndNamesAnImageWithoutTheBoard) {
  TempDir dir;
  test::WriteViews(Varied(), dir.path);
  cv::Mat blank(960, 1280, CV_8U, cv::Scalar(120));
  cv::imwrite(dir.path + "/empty_table.png", blank);
  std::ofstream(dir.path + "/broken.png") << "not a png";
  cv::imwrite(dir.path + "/small.png", cv::Mat(480, 640, CV_8U, cv::Scalar(0)));
  const ImagesCalibration c = CalibrateFromImages(dir.path, DenseSpec(), IntrinsicsOptions{});
  ASSERT_EQ(c.left_out.size(), 3u);
  std::map<std::string, std::string> why;
  for (const LeftOutImage& l : c.left_out) why[l.image] = l.reason;
  EXPECT_NE(why["empty_table.png"].find("no marker"), std::string::npos) << why["empty_table.png"];
  EXPECT_NE(why["broken.png"].find("not a readable image"), std::string::npos);
  EXPECT_NE(why["small.png"].find("640 x 480"), std::string::npos) << why["small.png"];
  EXPECT_EQ(c.intrinsics.view_names.size(), 20u);
  EXPECT_EQ(c.ToJson()["provenance"]["left_out"].size(), 3u);
}

// A chessboard has no markers, so the whole board must be in view: the boards stay nearer the
// image centre (findChessboardCornersSB takes seconds to give up on a view that cuts the board).
TEST(CalibrateImages, AChessboardGivesTheLensToo) {
  test::SyntheticBoard sb;
  sb.chessboard = true;
  sb.squares_x = 9;
  sb.squares_y = 7;
  sb.square_m = 0.020;
  sb.marker_m = 0.015;  // unused by a chessboard's drawing
  BoardSpec spec;
  spec.type = BoardSpec::Type::kChessboard;
  spec.squares_x = 9;
  spec.squares_y = 7;
  spec.square_mm = 20;
  TempDir dir;
  test::WriteViews(test::RenderViews(test::TrueLens(), sb, test::VariedPoses(test::TrueLens(), sb, 12, 0.45)), dir.path);
  const ImagesCalibration c = CalibrateFromImages(dir.path, spec, IntrinsicsOptions{});
  const Intrinsics t = test::TrueLens(), &e = c.intrinsics.camera;
  for (const LeftOutImage& l : c.left_out) EXPECT_EQ(l.reason, "chessboard not found") << l.image;
  EXPECT_GE(c.intrinsics.view_names.size(), 10u);
  EXPECT_NEAR(e.fx / t.fx, 1.0, 0.002) << e.fx;
  EXPECT_NEAR(e.fy / t.fy, 1.0, 0.002) << e.fy;
  EXPECT_NEAR(e.cx, t.cx, 1.0);
  EXPECT_NEAR(e.cy, t.cy, 1.0);
  EXPECT_LE(c.intrinsics.rms_px, 0.25);
  std::printf("chessboard: %zu views used, %zu left out; fx %.3f fy %.3f cx %.3f cy %.3f rms %.4f coverage %.3f\n",
              c.intrinsics.view_names.size(), c.left_out.size(), e.fx, e.fy, e.cx, e.cy, c.intrinsics.rms_px,
              c.intrinsics.coverage);
}

int RunCmd(const std::string& cmd, std::string* err = nullptr) {
  const std::string errfile = "/tmp/er_calib_err_" + std::to_string(getpid());
  const int rc = std::system((cmd + " >/dev/null 2>" + errfile).c_str());
  if (err) {
    std::ifstream in(errfile);
    err->assign(std::istreambuf_iterator<char>(in), {});
  }
  fs::remove(errfile);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

const std::string kEtex = std::string(ER_BIN_DIR) + "/etex";
// The dense board's file, written into `dir`.
std::string WriteBoard(const std::string& dir) {
  const std::string path = dir + "/dense-board.json";
  std::ofstream(path) << BoardSpecToJson(DenseSpec()).dump(2);
  return path;
}

TEST(CalibrateCli, WritesTheFileAndItsPicture) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  TempDir dir;
  fs::create_directory(dir.path + "/img");
  test::WriteViews(Varied(), dir.path + "/img");
  const std::string out = dir.path + "/out/calibration.json";
  ASSERT_EQ(RunCmd(kEtex + " calibrate --images " + dir.path + "/img --board " + WriteBoard(dir.path) + " --out " + out), 0);
  nlohmann::json j;
  std::ifstream(out) >> j;
  EXPECT_NEAR(j["camera"]["intrinsics"]["fx"].get<double>(), test::TrueLens().fx, 0.002 * test::TrueLens().fx);
  const cv::Mat png = cv::imread(dir.path + "/out/calibration-residuals.png");
  EXPECT_FALSE(png.empty());
}

TEST(CalibrateCli, RefusesTooFewViewsAndWritesNothing) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  TempDir dir;
  test::SyntheticSet few = Varied();
  few.images.resize(4);
  test::WriteViews(few, dir.path);
  const std::string out = dir.path + "/calibration.json";
  std::string err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate --images " + dir.path + " --board " + WriteBoard(dir.path) + " --out " + out, &err), 1);
  EXPECT_NE(err.find("only 4 usable board views"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir.path + "/calibration-residuals.png"));
}

TEST(CalibrateCli, RefusesViewsThatAreAllParallel) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  TempDir dir;
  const test::SyntheticBoard b = DenseBoard();
  test::WriteViews(test::RenderViews(test::TrueLens(), b, test::ParallelPoses(test::TrueLens(), b, 8)), dir.path);
  const std::string out = dir.path + "/calibration.json";
  std::string err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate --images " + dir.path + " --board " + WriteBoard(dir.path) + " --out " + out, &err), 1);
  EXPECT_NE(err.find("tilt hardly changes"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CalibrateCli, NamesTheBadBoardFileAndItsKey) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  TempDir dir;
  const std::string board = dir.path + "/board.json";
  std::ofstream(board) << R"({"type": "charuco", "squares_x": 7, "squares_y": 4, "square_mm": 30,
                              "marker_mm": 22, "dictionary": "DICT_5X5_100"})";
  std::string err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate --images " + dir.path + " --board " + board + " --out " + dir.path + "/c.json", &err),
            2);
  EXPECT_NE(err.find(board), std::string::npos) << err;
  EXPECT_NE(err.find("$.squares_y"), std::string::npos) << err;
  std::ofstream(board) << R"({"type": "charuco", "squares_x": 7, "squares_y": 5, "square_mm": 30,
                              "marker_mm": 22, "dictionary": "DICT_5X5_100", "size": 3})";
  EXPECT_EQ(RunCmd(kEtex + " calibrate --print-board " + board + " --out " + dir.path + "/b.svg", &err), 2);
  EXPECT_NE(err.find("$.size"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir.path + "/c.json"));
  EXPECT_FALSE(fs::exists(dir.path + "/b.svg"));
}

}  // namespace
}  // namespace er
