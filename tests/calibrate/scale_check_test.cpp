// etex calibrate --check end to end: the simulated rig (320 x 240 camera, rig-config/sim.json's
// lasers and mechanics) scans a 40 mm reference ball set 3.6 mm off the axis, 60 stops of 6 deg,
// once with the simulator's true calibration (the lens of sim.true_camera, sim.true_cam_from_table,
// the laser planes of sim.lasers in that camera's frame) and once with both laser planes moved
// 1 mm, which the check has to show as a ball of the wrong size. Then the refusals.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/geometry.h"
#include "common/json_reader.h"
#include "host/calibrate/reference_object.h"

namespace er {
namespace {

namespace fs = std::filesystem;

const std::string kEtex = std::string(ER_BIN_DIR) + "/etex";
constexpr double kDiameterMm = 40.0;

// Runs cmd; its stdout into *out, its stderr into *err.
int RunCmd(const std::string& cmd, std::string* out = nullptr, std::string* err = nullptr) {
  const std::string base = "/tmp/er_check_" + std::to_string(getpid());
  const int rc = std::system((cmd + " >" + base + ".out 2>" + base + ".err").c_str());
  auto slurp = [](const std::string& f, std::string* s) {
    if (!s) return;
    std::ifstream in(f);
    s->assign(std::istreambuf_iterator<char>(in), {});
  };
  slurp(base + ".out", out);
  slurp(base + ".err", err);
  fs::remove(base + ".out");
  fs::remove(base + ".err");
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// sim.json at 320 x 240 with the ball on the table and, as its calibration, the simulator's
// truth with every laser plane moved by plane_offset_m along its normal.
nlohmann::json CheckRig(double plane_offset_m) {
  nlohmann::json cfg;
  EXPECT_TRUE(ReadJsonFile(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json", cfg).ok());
  nlohmann::json& sim = cfg["sim"];
  // A neutral camera: the stripe detector reads raw codes, and sim.json's tone curve lifts the
  // stripe's dim tails above its threshold on the ball's grazing rim (96.9 % of the points
  // survive the sphere fit's rejection instead of over 98 %; the size is unchanged, -0.008 %).
  // This test is about the check's geometry.
  sim.erase("photometry");
  sim["object"] = "sphere";
  sim["object_scale"] = kDiameterMm * 1e-3;
  sim["object_offset_mm"] = {3.0, -2.0};
  cfg["camera"]["width"] = 320;
  cfg["camera"]["height"] = 240;
  // Half the pixels: the focal lengths and centre halve (pixel i spans [i, i + 1)), the lens's
  // distortion (normalised coordinates) stays.
  nlohmann::json& k = sim["true_camera"];
  k["width"] = 320;
  k["height"] = 240;
  for (const char* key : {"fx", "fy", "cx", "cy"}) k[key] = k[key].get<double>() / 2;
  nlohmann::json& cal = cfg["calibration"];
  cal["camera"]["intrinsics"] = k;
  cal["scanner"]["intrinsics"] = k;
  cal["camera"]["cam_from_table"] = sim["true_cam_from_table"];
  cal["scanner"]["scanner_from_table"] = sim["true_cam_from_table"];
  Pose3 cam_from_table;
  EXPECT_TRUE(PoseFromJson(sim["true_cam_from_table"], cam_from_table, "true_cam_from_table").ok());
  cal["lasers"] = nlohmann::json::array();
  for (const nlohmann::json& l : sim["lasers"]) {
    const std::vector<double> p = l["plane_table"].get<std::vector<double>>();
    const Vec3 n_table = Vec3(p[0], p[1], p[2]).normalized();
    const double d_table = p[3] / Vec3(p[0], p[1], p[2]).norm();
    const Vec3 n = cam_from_table.linear() * n_table;
    const double d = d_table - n.dot(cam_from_table.translation()) + plane_offset_m;
    cal["lasers"].push_back({{"line", l["line"]}, {"plane_cam", {n.x(), n.y(), n.z(), d}}});
  }
  cfg["profiles"]["check-small"] = {{"passes", {{{"pass", "range"}, {"count", 60}, {"step_deg", 6.0}}}}};
  return cfg;
}

// One capture of `profile` on `cfg` under a fresh /tmp folder; "" when it failed.
struct Capture {
  std::string root, dataset;
  Capture(const nlohmann::json& cfg, const std::string& profile) {
    char tmpl[] = "/tmp/er_check_XXXXXX";
    root = mkdtemp(tmpl);
    std::ofstream(root + "/rig.json") << cfg.dump(1);
    if (RunCmd(kEtex + " demo --config " + root + "/rig.json --out " + root + "/cap --profile " + profile +
               " --clock virtual") != 0)
      return;
    for (const auto& e : fs::directory_iterator(root + "/cap"))
      if (e.is_directory() && e.path().filename() != "spool") dataset = e.path().string();
  }
  ~Capture() { fs::remove_all(root); }
};

const std::string kReference = std::string(ER_SOURCE_DIR) + "/boards/reference-sphere-40mm.json";

nlohmann::json CheckJson(const std::string& dataset) {
  std::string out, err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate --check " + dataset + " --reference " + kReference + " --json", &out, &err),
            0)
      << err;
  return nlohmann::json::parse(out, nullptr, false);
}

TEST(ScaleCheck, TheTrueCalibrationMeasuresTheBall) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  const Capture cap(CheckRig(0.0), "check-small");
  ASSERT_FALSE(cap.dataset.empty()) << "capture failed";
  const nlohmann::json j = CheckJson(cap.dataset);
  ASSERT_TRUE(j.is_object()) << j;
  std::printf("true calibration: %s\n", j.dump().c_str());
  EXPECT_EQ(j["profiles"].get<int>(), 120);
  // The ball spans about 30 image rows: some 30 points per profile.
  EXPECT_GT(j["points"].get<int>(), 3000);
  EXPECT_GT(j["inliers"].get<int>(), 0.98 * j["points"].get<int>());
  EXPECT_DOUBLE_EQ(j["reference"]["diameter_mm"].get<double>(), kDiameterMm);
  EXPECT_NEAR(j["diameter_mm"].get<double>(), kDiameterMm, 0.04);  // the 0.1 % target
  EXPECT_TRUE(j["within_target"].get<bool>());
  // A pixel is about 1.3 mm on the ball; the stripe's peak is found to a fifth of one.
  EXPECT_LT(j["rms_mm"].get<double>(), 0.3);
  // The table top where the calibration says, the ball 3.6 mm off the axis, its centre 20 mm up.
  EXPECT_NEAR(j["axis_distance_mm"].get<double>(), std::hypot(3.0, 2.0), 0.1);
  EXPECT_NEAR(j["centre_table_m"][2].get<double>(), 0.02, 1e-4);
  // Each laser alone, on half the points, finds the same ball.
  ASSERT_EQ(j["lasers"].size(), 2u);
  for (const nlohmann::json& l : j["lasers"]) {
    EXPECT_NEAR(l["diameter_mm"].get<double>(), kDiameterMm, 0.08) << l;
    EXPECT_TRUE(l["table"]["fitted"].get<bool>()) << l;
    EXPECT_NEAR(l["table"]["height_mm"].get<double>(), 0.0, 0.05) << l;
  }
  EXPECT_LT(j["laser_centres_mm"].get<double>(), 0.15);
}

TEST(ScaleCheck, LaserPlanesOneMillimetreOffShowAsAWrongSize) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  const Capture cap(CheckRig(0.001), "check-small");
  ASSERT_FALSE(cap.dataset.empty()) << "capture failed";
  const nlohmann::json j = CheckJson(cap.dataset);
  ASSERT_TRUE(j.is_object()) << j;
  std::printf("planes 1 mm off: %s\n", j.dump().c_str());
  // Both planes moved the same way along +x of the table: one laser's ball shrinks, the other's
  // grows, each by several per cent; together they make a ball whose size is off and whose
  // points scatter far beyond the stripe's noise.
  ASSERT_EQ(j["lasers"].size(), 2u);
  const double a = j["lasers"][0]["diameter_mm"].get<double>(), b = j["lasers"][1]["diameter_mm"].get<double>();
  EXPECT_GT(std::abs(a - kDiameterMm), 2.0);
  EXPECT_GT(std::abs(b - kDiameterMm), 2.0);
  EXPECT_GT(std::abs(a - b), 4.0);
  EXPECT_GT(j["rms_mm"].get<double>(), 1.0);
  EXPECT_GT(std::abs(j["error_pct"].get<double>()), 0.1);
  EXPECT_FALSE(j["within_target"].get<bool>());
  // The table top rises out of the 0.5 mm margin: found as a plane, it is still left out.
  for (const nlohmann::json& l : j["lasers"]) {
    EXPECT_TRUE(l["table"]["fitted"].get<bool>()) << l;
    EXPECT_GT(std::abs(l["table"]["height_mm"].get<double>()), 0.5) << l;
  }
  EXPECT_NEAR(j["diameter_mm"].get<double>(), kDiameterMm, 1.0);
  std::string out, err;
  ASSERT_EQ(RunCmd(kEtex + " calibrate --check " + cap.dataset + " --reference " + kReference, &out, &err), 0)
      << err;
  EXPECT_NE(out.find("recalibrate"), std::string::npos) << out;
}

TEST(ScaleCheck, RefusesACaptureWithoutALineLaserRangePass) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  nlohmann::json cfg = CheckRig(0.0);
  cfg["range_scanner"]["backend"] = "sim";  // organised range images, no profiles
  cfg["profiles"]["tiny"] = {{"passes", {{{"pass", "range"}, {"count", 2}, {"step_deg", 90.0}}}}};
  const Capture cap(cfg, "tiny");
  ASSERT_FALSE(cap.dataset.empty()) << "capture failed";
  std::string out, err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate --check " + cap.dataset + " --reference " + kReference, &out, &err), 1);
  EXPECT_NE(err.find("no line-laser range pass"), std::string::npos) << err;
  EXPECT_TRUE(out.empty()) << out;
}

TEST(ScaleCheck, RefusesTooFewPointsOnTheBall) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  nlohmann::json cfg = CheckRig(0.0);
  cfg["sim"]["object_scale"] = 0.0008;  // a 0.8 mm ball: hardly a stripe row above the table
  cfg["profiles"]["tiny"] = {{"passes", {{{"pass", "range"}, {"count", 4}, {"step_deg", 90.0}}}}};
  const Capture cap(cfg, "tiny");
  ASSERT_FALSE(cap.dataset.empty()) << "capture failed";
  std::string out, err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate --check " + cap.dataset + " --reference " + kReference, &out, &err), 1);
  EXPECT_NE(err.find("sphere fit:"), std::string::npos) << err;
  EXPECT_NE(err.find("at least 20 are needed"), std::string::npos) << err;
}

TEST(ScaleCheck, TheRepoReferenceFileLoads) {
  ReferenceObject r;
  const Status s = LoadReferenceObject(kReference, r);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(r.type, ReferenceObject::Type::kSphere);
  EXPECT_DOUBLE_EQ(r.diameter_mm, kDiameterMm);
}

TEST(ScaleCheck, ABadReferenceFileIsNamedWithItsJsonPath) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  char tmpl[] = "/tmp/er_check_ref_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string ref = dir + "/ball.json";
  std::ofstream(ref) << R"({"type": "cube", "diameter_mm": -4})";
  std::string out, err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate --check " + dir + " --reference " + ref, &out, &err), 2);
  EXPECT_NE(err.find(ref), std::string::npos) << err;
  EXPECT_NE(err.find("$.type"), std::string::npos) << err;
  EXPECT_NE(err.find("$.diameter_mm"), std::string::npos) << err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace er
