// `etex eval-align` on real images: the Middlebury dino imported, its silhouette hull carved,
// one view's given calibration perturbed to 10 px RMS and recovered against the hull (frame
// mode, normals and the silhouette term: the hull has no reflectance), and not recovered without
// the term. Runs the built etex; skips without it or without the shared data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "er-eval-align-mb-XXXXXX").string();
    path_ = mkdtemp(tmpl.data()) ? tmpl : std::string();
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

int Shell(const std::string& cmd) { return std::system((cmd + " 2>/dev/null").c_str()); }

// Imports the dino, carves its hull (default settings), scores view 1 from a 10 px start with and
// without the silhouette term; the results' JSON.
std::pair<nlohmann::json, nlohmann::json> ScoreDinoView1(bool& skipped) {
  skipped = true;
  const std::string src = std::string(ER_SHARED_DATA_DIR) + "/middlebury/dinoSparseRing";
  const std::string etex = std::string(ER_BIN_DIR) + "/etex";
  if (!fs::exists(src + "/dinoSR_par.txt") || !fs::exists(etex)) return {};
  skipped = false;
  TempDir tmp;
  EXPECT_FALSE(tmp.path().empty());
  const std::string ds = tmp.path() + "/dino", hull = tmp.path() + "/hull", out = tmp.path() + "/eval.json";
  EXPECT_EQ(Shell(etex + " import middlebury " + src + " --out " + ds), 0);
  EXPECT_EQ(Shell(etex + " hull " + ds + " --out " + hull + " > /dev/null"), 0);
  // The dino has no rig calibration: rig mode is refused, and so is the reflectance the hull lacks.
  const std::string eval = etex + " eval-align " + ds + " --mesh " + hull + "/mesh.ply";
  EXPECT_NE(Shell(eval + " --no-reflectance --modes rig --trials 1 > /dev/null"), 0);
  EXPECT_NE(Shell(eval + " --views 1 --trials 1 > /dev/null"), 0);
  // The dark cloth behind the dino is above the default background level: the import records
  // the level that separates it (capture.json $.import.object_level), and the term reads that.
  const std::string run = eval + " --no-reflectance --views 1 --trials 1 --bands 10-10 --json";
  EXPECT_EQ(Shell(run + " > " + out), 0);
  EXPECT_EQ(Shell(run + " --no-silhouette > " + out + ".off"), 0);
  std::ifstream in(out), off(out + ".off");
  return {nlohmann::json::parse(in, nullptr, false), nlohmann::json::parse(off, nullptr, false)};
}

TEST(EvalAlignMiddlebury, ScoresAPerturbedDinoViewInFrameMode) {
  bool skipped = false;
  const auto [j, off] = ScoreDinoView1(skipped);
  if (skipped) GTEST_SKIP() << "no shared Middlebury data or no built etex";
  ASSERT_TRUE(j.is_object());
  ASSERT_TRUE(off.is_object());
  EXPECT_TRUE(j["properties"]["silhouette"]["frame"].get<bool>());  // on by default without the reflectance
  EXPECT_FALSE(off["properties"]["silhouette"]["frame"].get<bool>());
  EXPECT_DOUBLE_EQ(j["properties"]["silhouette_level"].get<double>(), 0.19);
  EXPECT_FALSE(j["rig_calibration"].get<bool>());
  EXPECT_FALSE(j["properties"]["reflectance"].get<bool>());
  ASSERT_EQ(j["views"], nlohmann::json::array({1}));
  ASSERT_EQ(j["results"].size(), 1u);
  const nlohmann::json& b = j["results"][0];
  EXPECT_EQ(b["mode"], "frame");
  EXPECT_EQ(b["frames"].get<int>(), 1);
  // The start really is 10 px off the given calibration (PerturbToRms hits its target within 1 %).
  EXPECT_NEAR(b["median_start_px"].get<double>(), 10.0, 0.15);
  const double on_px = b["median_final_px"].get<double>();
  const double off_px = off["results"][0]["median_final_px"].get<double>();
  std::printf("dino view 1: 10 px -> %.3f px in %.2f s (without the silhouette term %.3f px)\n", on_px,
              b["seconds_per_frame"].get<double>(), off_px);
  // Measured 0.38 px with the term, 8.2 px without: the normals of a hull alone peak elsewhere.
  EXPECT_LT(on_px, 1.0);
  EXPECT_GT(off_px, 2.0);
}

}  // namespace
