// etex calibrate DATASET end to end on a small calibration capture of the simulated rig
// (rigd through `etex demo`, 13 stops of 15 deg over +-90 deg at the two board tilts of
// rig-config/sim.json, under both lights), held against the simulator's truth: the lens of
// ground_truth/camera_truth.json, the true cam_from_table, the lasers' planes of sim.lasers and
// the lights' positions of sim.lights.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "common/json_reader.h"
#include "common/rig_config.h"
#include "host/calibrate/calibrate_sweep.h"
#include "host/calibrate/sweep_truth.h"

namespace er {
namespace {

namespace fs = std::filesystem;

const std::string kEtex = std::string(ER_BIN_DIR) + "/etex";

int RunCmd(const std::string& cmd, std::string* err = nullptr) {
  const std::string errfile = "/tmp/er_sweep_err_" + std::to_string(getpid());
  const int rc = std::system((cmd + " >/dev/null 2>" + errfile).c_str());
  if (err) {
    std::ifstream in(errfile);
    err->assign(std::istreambuf_iterator<char>(in), {});
  }
  fs::remove(errfile);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The small capture, made once per process under /tmp and removed at exit.
struct SmallCapture {
  std::string root, dataset, board;
  SmallCapture() {
    char tmpl[] = "/tmp/er_sweep_XXXXXX";
    root = mkdtemp(tmpl);
    nlohmann::json cfg;
    if (!ReadJsonFile(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json", cfg).ok()) return;
    // sim.json's person holds up the white card first, then props the board twice.
    cfg["profiles"]["calibrate-small"] = {
        {"passes",
         {{{"pass", "calibration"}, {"subject", "white-card"}, {"count", 1}, {"step_deg", 0.0}, {"lights", {0}},
           {"exposures", {1.0 / 1024, 1.0 / 512, 1.0 / 256, 1.0 / 128, 1.0 / 64, 1.0 / 32, 1.0 / 16, 1.0 / 8, 0.25, 0.5,
                          1.0, 2.0}}},
          {{"pass", "calibration"}, {"count", 13}, {"step_deg", 15.0}, {"start_deg", -90.0},
           {"lights", {0, 1}}, {"board_tilts", 2}}}}};
    std::ofstream(root + "/rig.json") << cfg.dump(1);
    if (RunCmd(kEtex + " demo --config " + root + "/rig.json --out " + root + "/cap --profile calibrate-small "
               "--clock virtual") != 0)
      return;
    for (const auto& e : fs::directory_iterator(root + "/cap"))
      if (e.is_directory() && e.path().filename() != "spool") dataset = e.path().string();
    // The board file of sim.board: its table_offset_mm is the lowest corner row's height above
    // the table in the first tilt (margin and one square, leaning back by the tilt).
    const nlohmann::json& sb = cfg["sim"]["board"];
    nlohmann::json spec = sb["spec"];
    const double tilt = sb["tilts_deg"][0].get<double>() * M_PI / 180;
    spec["table_offset_mm"] = (sb.value("margin_mm", 10.0) + spec["square_mm"].get<double>()) * std::cos(tilt);
    board = root + "/board.json";
    std::ofstream(board) << spec.dump(1);
  }
  ~SmallCapture() { fs::remove_all(root); }
};

const SmallCapture& Capture() {
  static SmallCapture c;
  return c;
}

// A copy of the capture folder at `to`.
std::string CopyCapture(const std::string& to) {
  fs::copy(Capture().dataset, to, fs::copy_options::recursive);
  return to;
}

TEST(SweepDataset, RecoversTheSimulatedRig) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  const SmallCapture& cap = Capture();
  ASSERT_FALSE(cap.dataset.empty()) << "the small calibration capture failed (etex demo)";
  Dataset d;
  ASSERT_TRUE(OpenDataset(cap.dataset, d).ok());
  EXPECT_TRUE(d.problems.empty());
  BoardSpec b;
  ASSERT_TRUE(LoadBoardSpec(cap.board, b).ok());
  const SweepCalibration c = CalibrateFromDataset(d, b, SweepOptions{});
  const nlohmann::json t = CompareWithTruth(d, c);
  ASSERT_FALSE(t.is_null());
  std::printf("%s\n", t.dump(1).c_str());
  std::printf("rms %.4f px coverage %.3f views %zu\n", c.intrinsics.rms_px, c.intrinsics.coverage,
              c.intrinsics.view_names.size());
  // The lens, also straight against the truth file's first frame.
  nlohmann::json truth;
  ASSERT_TRUE(ReadJsonFile(cap.dataset + "/ground_truth/camera_truth.json", truth).ok());
  const double true_fx = truth["frames"][0]["intrinsics"]["fx"].get<double>();
  EXPECT_NEAR(c.intrinsics.camera.fx / true_fx, 1.0, 0.002);
  EXPECT_NEAR(t["intrinsics"]["fx_rel"].get<double>(), c.intrinsics.camera.fx / true_fx - 1, 1e-12);
  EXPECT_LE(c.intrinsics.rms_px, 0.25);
  EXPECT_LE(std::abs(t["intrinsics"]["fy_rel"].get<double>()), 0.002);
  EXPECT_LE(std::abs(t["intrinsics"]["cx_px"].get<double>()), 1.0);
  EXPECT_LE(std::abs(t["intrinsics"]["cy_px"].get<double>()), 1.0);
  EXPECT_LE(t["intrinsics"]["lens_median_px"].get<double>(), 0.1);
  EXPECT_LE(t["intrinsics"]["lens_p95_px"].get<double>(), 0.3);
  EXPECT_GE(c.intrinsics.coverage, 0.8);
  // Measured 0.034 deg and 0.17 mm (in the estimate's camera frame, sweep_truth.h); the full
  // 37-stop capture gives 0.020 deg and 0.04 mm.
  EXPECT_LE(t["axis"]["direction_deg"].get<double>(), 0.05);
  EXPECT_LE(t["axis"]["position_mm"].get<double>(), 0.5);
  // The origin on the table surface, through the board file's table_offset_mm of the first tilt.
  EXPECT_LE(std::abs(t["axis"]["origin_height_mm"].get<double>()), 0.2);
  ASSERT_EQ(c.lasers.size(), 2u);
  ASSERT_EQ(t["lasers"].size(), 2u);
  for (const auto& [line, f] : t["lasers"].items()) {
    EXPECT_LE(f["normal_deg"].get<double>(), 0.05) << line;
    EXPECT_LE(std::abs(f["offset_mm"].get<double>()), 0.2) << line;
  }
  // The camera's vignetting, colour cast and tone curve (sim.json's sim.photometry), from the
  // white card: the flat field and white balance within 1 % of the truth over the image.
  ASSERT_TRUE(c.photometry_fitted);
  const nlohmann::json& ph = t["photometry"];
  EXPECT_LE(ph["flat_field_max_rel"].get<double>(), 0.01);
  for (int ch = 0; ch < 3; ++ch) EXPECT_LE(std::abs(ph["white_balance_rel"][ch].get<double>()), 0.01) << ch;
  EXPECT_LE(ph["response_max_rel"].get<double>(), 0.02);
  EXPECT_EQ(c.photometry.exposures, 12);
}

TEST(SweepDataset, EtexWritesACalibrationTheRigConfigAccepts) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  const SmallCapture& cap = Capture();
  ASSERT_FALSE(cap.dataset.empty());
  const std::string out = cap.root + "/cli/calibration.json";
  ASSERT_EQ(RunCmd(kEtex + " calibrate " + cap.dataset + " --board " + cap.board + " --out " + out), 0);
  EXPECT_TRUE(fs::exists(cap.root + "/cli/calibration-residuals.png"));
  // A rig-config naming the file loads it.
  nlohmann::json cfg;
  ASSERT_TRUE(ReadJsonFile(cap.root + "/rig.json", cfg).ok());
  cfg["calibration"] = "cli/calibration.json";
  std::ofstream(cap.root + "/rig-file.json") << cfg.dump(1);
  RigConfig rc;
  const Status s = LoadRigConfig(cap.root + "/rig-file.json", rc);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(rc.calibration.lasers.size(), 2u);
  EXPECT_TRUE(rc.calibration.scanner_from_table.isApprox(rc.calibration.cam_from_table));
}

TEST(SweepDataset, RefusesACaptureWithoutACalibrationPass) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  ASSERT_FALSE(Capture().dataset.empty());
  const std::string ds = CopyCapture(Capture().root + "/no-pass");
  std::ifstream in(ds + "/tags.jsonl");
  std::string line, tags;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(line);
    if (j.value("pass", "") == "calibration") j["pass"] = "colour";
    tags += j.dump() + "\n";
  }
  in.close();
  std::ofstream(ds + "/tags.jsonl") << tags;
  const std::string out = Capture().root + "/no-pass-out/calibration.json";
  std::string err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate " + ds + " --board " + Capture().board + " --out " + out, &err), 2);
  EXPECT_NE(err.find("no calibration pass"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(SweepDataset, RefusesALaserNeverSeenOnTheBoard) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  ASSERT_FALSE(Capture().dataset.empty());
  const std::string ds = CopyCapture(Capture().root + "/dark-laser");
  Dataset d;
  ASSERT_TRUE(OpenDataset(ds, d, false).ok());
  // laser_right's frames replaced by the laser-off frame of their stop: its light never shows.
  int replaced = 0;
  for (const FrameTag* on : d.Frames(Pass::kCalibration)) {
    if (on->laser != "laser_right") continue;
    for (const FrameTag* off : d.Frames(Pass::kCalibration))
      if (off->laser.empty() && off->light_id == on->light_id && off->board_tilt == on->board_tilt &&
          off->step_index == on->step_index) {
        fs::copy_file(d.PathOf(*off), d.PathOf(*on), fs::copy_options::overwrite_existing);
        ++replaced;
      }
  }
  ASSERT_GT(replaced, 0);
  const std::string out = Capture().root + "/dark-out/calibration.json";
  std::string err;
  EXPECT_EQ(RunCmd(kEtex + " calibrate " + ds + " --board " + Capture().board + " --out " + out, &err), 1);
  EXPECT_NE(err.find("laser laser_right"), std::string::npos) << err;
  EXPECT_NE(err.find("never seen on the board"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(Capture().root + "/dark-out/calibration-residuals.png"));
}

// The typed-in light positions of the capture's calibration (rig-config/sim.json's, a few cm off
// the truth on purpose).
Vec3 TypedIn(const Dataset& d, int id) {
  for (const nlohmann::json& l : d.calibration["lights"])
    if (l["id"].get<int>() == id) {
      const std::vector<double> p = l["position_table"].get<std::vector<double>>();
      return Vec3(p[0], p[1], p[2]);
    }
  ADD_FAILURE() << "no typed-in light " << id;
  return Vec3::Zero();
}

Vec3 TrueLight(const Dataset& d, int id) {
  for (const nlohmann::json& l : d.rig_config["sim"]["lights"])
    if (l["id"].get<int>() == id) {
      const std::vector<double> p = l["position_table"].get<std::vector<double>>();
      return Vec3(p[0], p[1], p[2]);
    }
  ADD_FAILURE() << "no sim light " << id;
  return Vec3::Zero();
}

TEST(SweepDataset, FitsEachLightFromTheBoardsShading) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  const SmallCapture& cap = Capture();
  ASSERT_FALSE(cap.dataset.empty()) << "the small calibration capture failed (etex demo)";
  Dataset d;
  ASSERT_TRUE(OpenDataset(cap.dataset, d).ok());
  BoardSpec b;
  ASSERT_TRUE(LoadBoardSpec(cap.board, b).ok());
  const SweepCalibration c = CalibrateFromDataset(d, b, SweepOptions{});
  // The board views (and the lasers' frames) come from light 0's run only.
  EXPECT_EQ(c.intrinsics.view_names.size() + c.left_out.size(), 26u);
  // Light 1's stops have no laser frames, and the session start says so: etex info finds no gap.
  std::string info_err;
  EXPECT_EQ(RunCmd(kEtex + " info " + cap.dataset, &info_err), 0) << info_err;
  ASSERT_EQ(c.lights.size(), 2u);
  const nlohmann::json t = CompareWithTruth(d, c);
  ASSERT_EQ(t["lights"].size(), 2u) << t.dump(1);
  for (const LightResult& l : c.lights) {
    ASSERT_TRUE(l.fitted) << l.id << ": " << l.note;
    const double err = (l.position_table - TrueLight(d, l.id)).norm(), typed = (TypedIn(d, l.id) - TrueLight(d, l.id)).norm();
    std::printf("light %d: %.2f mm from the truth (typed-in %.1f mm), rms %.5f, %d samples in %d views of %d frames\n",
                l.id, err * 1e3, typed * 1e3, l.fit.rms, l.fit.samples, l.fit.views, l.frames);
    EXPECT_EQ(l.frames, 26) << l.id;
    EXPECT_LE(err, 0.010) << l.id;
    EXPECT_LT(err, typed / 2) << l.id << ": the fit must improve on the typed-in position";
    EXPECT_NEAR(t["lights"][std::to_string(l.id)]["position_mm"].get<double>(), err * 1e3, 1e-6);
    // Camera noise of 0.8 levels and 8-bit steps: about 0.003 in linear intensity at mid-grey.
    EXPECT_LE(l.fit.rms, 0.01) << l.id;
    EXPECT_GE(l.fit.views, 20) << l.id;
  }
  const nlohmann::json j = c.ToJson();
  ASSERT_EQ(j["lights"].size(), 2u);
  EXPECT_TRUE(j["residuals"]["lights"].contains("0"));
  EXPECT_TRUE(j["residuals"]["lights"].contains("1"));
}

TEST(SweepDataset, KeepsTheTypedInPositionOfALightWhoseFramesAreDark) {
  ASSERT_TRUE(fs::exists(kEtex)) << kEtex;
  ASSERT_FALSE(Capture().dataset.empty());
  const std::string ds = CopyCapture(Capture().root + "/dark-light");
  Dataset d;
  ASSERT_TRUE(OpenDataset(ds, d, false).ok());
  // Light 1's frames black: as if its lamp never came on (and the room were dark).
  int replaced = 0;
  for (const FrameTag* t : d.Frames(Pass::kCalibration)) {
    if (t->light_id != 1) continue;
    const cv::Mat black = cv::Mat::zeros(t->height, t->width, CV_8UC3);
    ASSERT_TRUE(cv::imwrite(d.PathOf(*t), black));
    ++replaced;
  }
  ASSERT_EQ(replaced, 26);
  const std::string out = Capture().root + "/dark-light-out/calibration.json";
  std::string err;
  ASSERT_EQ(RunCmd(kEtex + " calibrate " + ds + " --board " + Capture().board + " --out " + out, &err), 0) << err;
  EXPECT_NE(err.find("light 1"), std::string::npos) << err;
  EXPECT_NE(err.find("typed-in position is kept"), std::string::npos) << err;
  nlohmann::json j;
  ASSERT_TRUE(ReadJsonFile(out, j).ok());
  ASSERT_EQ(j["lights"].size(), 2u);
  for (const nlohmann::json& l : j["lights"]) {
    const int id = l["id"].get<int>();
    const std::vector<double> p = l["position_table"].get<std::vector<double>>();
    const Vec3 pos(p[0], p[1], p[2]);
    if (id == 1) {
      EXPECT_EQ(pos, TypedIn(d, 1)) << "the typed-in position, unchanged";
    } else {
      EXPECT_LE((pos - TrueLight(d, 0)).norm(), 0.010) << "light 0 is still fitted";
    }
  }
  EXPECT_FALSE(j["residuals"]["lights"].contains("1"));
  const std::string why = j["provenance"]["lights"]["1"].get<std::string>();
  EXPECT_NE(why.find("typed-in position is kept"), std::string::npos) << why;
  EXPECT_NE(why.find("0 with a board pose"), std::string::npos) << why;
}

}  // namespace
}  // namespace er
