#include "common/rig_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <Eigen/Geometry>

#include "common/json_reader.h"

namespace er {
namespace {

nlohmann::json SimJson() {
  nlohmann::json j;
  EXPECT_TRUE(ReadJsonFile(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json", j).ok());
  return j;
}

// Parses j and returns the problem list ("" when it loads).
std::string Problems(const nlohmann::json& j) {
  RigConfig c;
  Status s = ParseRigConfig(j, c, "test.json");
  return s.ok() ? std::string() : s.message();
}

TEST(RigConfig, ShippedConfigsLoad) {
  RigConfig c;
  Status s = LoadRigConfig(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json", c);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_EQ(c.profiles.at("default").passes.size(), 2u);
  EXPECT_EQ(c.profiles.at("default").passes[1].count, 120);
  EXPECT_EQ(c.lines.at("enable").active_low, true);
  EXPECT_EQ(c.lights.size(), 2u);
  // The simulated rig needs calibrating: its calibration is a nominal lens without distortion,
  // while the lens it renders through distorts (a moderate barrel, as a real one's) with its
  // principal point off centre, and its camera sits elsewhere than the typed-in pose.
  EXPECT_NEAR(c.calibration.camera.fx, 900.0, 1e-9);
  EXPECT_FALSE(c.calibration.camera.HasDistortion());
  ASSERT_TRUE(c.sim.true_camera.has_value());
  EXPECT_NEAR(c.sim.true_camera->fx, 903.7, 1e-9);
  EXPECT_NEAR(c.sim.true_camera->k1, -0.1, 1e-12);
  EXPECT_GT(std::abs(c.sim.true_camera->cx - c.calibration.camera.cx), 5.0);
  ASSERT_TRUE(c.sim.true_cam_from_table.has_value());
  const double off_deg =
      Eigen::AngleAxisd(c.sim.true_cam_from_table->linear() * c.calibration.cam_from_table.linear().transpose())
          .angle() * 180 / M_PI;
  EXPECT_NEAR(off_deg, 2.0, 1e-6);
  // The default scan's range pass is the line lasers', as on a real rig.
  EXPECT_EQ(c.range_scanner.backend, "line-laser");
  EXPECT_EQ(c.profiles.at("default").passes[0].count, 400);
  // The real rigs' configs name a calibration file and scan with line lasers.
  for (const char* name : {"pi-stepper", "grbl"}) {
    RigConfig r;
    const std::string path = std::string(ER_SOURCE_DIR) + "/rig-config/" + name + ".json";
    nlohmann::json j;
    ASSERT_TRUE(ReadJsonFile(path, j).ok());
    EXPECT_TRUE(j["calibration"].is_string()) << name;
    const Status rs = LoadRigConfig(path, r);
    ASSERT_TRUE(rs.ok()) << rs.ToString();
    EXPECT_EQ(r.range_scanner.backend, "line-laser") << name;
    EXPECT_TRUE(r.profiles.count("calibrate")) << name;
  }
}

TEST(RigConfig, DistortionMustBeFiveCoefficients) {
  auto j = SimJson();
  j["calibration"]["camera"]["intrinsics"]["distortion"] = {-0.1, 0.02};
  const std::string p = Problems(j);
  EXPECT_NE(p.find("$.calibration.camera.intrinsics.distortion"), std::string::npos) << p;
  j["calibration"]["camera"]["intrinsics"]["distortion"] = {-0.1, 0.02, 0, 0, 1e6};
  EXPECT_NE(Problems(j).find("distortion"), std::string::npos);
  j["calibration"]["camera"]["intrinsics"].erase("distortion");
  EXPECT_EQ(Problems(j), "");
}

TEST(RigConfig, UnknownKeyIsAnErrorWithItsPath) {
  auto j = SimJson();
  j["camera"]["exposure"] = 5;  // the key is exposure_us
  const std::string p = Problems(j);
  EXPECT_NE(p.find("$.camera.exposure: unknown key"), std::string::npos) << p;
}

TEST(RigConfig, WrongTypeNamesFieldAndExpectation) {
  auto j = SimJson();
  j["camera"]["width"] = "wide";
  const std::string p = Problems(j);
  EXPECT_NE(p.find("$.camera.width: expected an integer"), std::string::npos) << p;
  EXPECT_NE(p.find("\"wide\""), std::string::npos) << p;
}

TEST(RigConfig, OutOfRangeNamesTheRange) {
  auto j = SimJson();
  j["turntable"]["microsteps"] = 0;
  const std::string p = Problems(j);
  EXPECT_NE(p.find("$.turntable.microsteps: expected an integer in [1, 256], got 0"),
            std::string::npos) << p;
}

TEST(RigConfig, MissingRequiredSection) {
  auto j = SimJson();
  j.erase("camera");
  EXPECT_NE(Problems(j).find("$.camera: missing (required)"), std::string::npos);
}

TEST(RigConfig, BadEnumListsTheChoices) {
  auto j = SimJson();
  j["camera"]["backend"] = "webcam";
  const std::string p = Problems(j);
  EXPECT_NE(p.find("$.camera.backend: expected one of \"sim\", \"v4l2\", \"libcamera\""),
            std::string::npos) << p;
}

TEST(RigConfig, BadPoseIsReported) {
  auto j = SimJson();
  j["calibration"]["camera"]["cam_from_table"][0] = 5.0;  // no longer a rotation
  EXPECT_NE(Problems(j).find("$.calibration.camera.cam_from_table: the 3x3 block is not a rotation"),
            std::string::npos);
  j = SimJson();
  j["calibration"]["camera"]["cam_from_table"] = {1, 2, 3};
  EXPECT_NE(Problems(j).find("expected a 4x4 row-major array of 16 numbers"), std::string::npos);
}

TEST(RigConfig, LineReferencesAreCrossChecked) {
  auto j = SimJson();
  j["turntable"]["step_line"] = "stepp";
  EXPECT_NE(Problems(j).find("$.turntable.step_line: names line \"stepp\", which is not in $.lines"),
            std::string::npos);
  j = SimJson();
  j["button"]["line"] = "light0";  // an output used as an input
  EXPECT_NE(Problems(j).find("$.button.line: line \"light0\" must be an input"), std::string::npos);
  j = SimJson();
  j["profiles"]["default"]["passes"][1]["lights"] = {0, 5};
  EXPECT_NE(Problems(j).find("light id 5 is not in $.lights"), std::string::npos);
}

TEST(RigConfig, EveryProblemIsReportedAtOnce) {
  auto j = SimJson();
  j["camera"]["width"] = -1;
  j["uplink"]["port"] = 70000;
  j["sim"]["colour"] = "red";
  const std::string p = Problems(j);
  EXPECT_NE(p.find("3 problems"), std::string::npos) << p;
  EXPECT_NE(p.find("$.camera.width"), std::string::npos);
  EXPECT_NE(p.find("$.uplink.port"), std::string::npos);
  EXPECT_NE(p.find("$.sim.colour: unknown key"), std::string::npos);
}

TEST(RigConfig, SyntaxErrorNamesFileLineAndColumn) {
  const std::string path = ::testing::TempDir() + "/broken.json";
  std::ofstream(path) << "{\n  \"name\": \"x\",\n  \"camera\": {,}\n}\n";
  RigConfig c;
  Status s = LoadRigConfig(path, c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(path + ":3:"), std::string::npos) << s.message();
}

TEST(RigConfig, MissingFile) {
  RigConfig c;
  Status s = LoadRigConfig("/nonexistent/rig.json", c);
  EXPECT_EQ(s.code(), Code::kNotFound);
  EXPECT_NE(s.message().find("/nonexistent/rig.json"), std::string::npos);
}

TEST(RigConfig, CalibrationSizeMustMatchCamera) {
  auto j = SimJson();
  j["camera"]["width"] = 1280;
  EXPECT_NE(Problems(j).find("$.calibration.camera: size differs"), std::string::npos);
}

// A rig-config whose calibration is a file name, both written into a fresh folder.
struct CalibrationFileRig {
  std::string dir, rig, cal;
  explicit CalibrationFileRig(const std::string& name, const nlohmann::json& calibration) {
    dir = ::testing::TempDir() + "/calfile-" + name;
    std::filesystem::create_directories(dir + "/cal");
    rig = dir + "/rig.json";
    cal = dir + "/cal/sweep.json";
    nlohmann::json j = SimJson();
    j["calibration"] = "cal/sweep.json";
    std::ofstream(rig) << j.dump(1);
    if (!calibration.is_null()) std::ofstream(cal) << calibration.dump(1);
  }
};

// What etex calibrate writes: the inline section plus residuals and provenance.
nlohmann::json SweepFile() {
  nlohmann::json cal = SimJson()["calibration"];
  cal["camera"]["intrinsics"]["fx"] = 905.5;
  cal["residuals"] = {{"rms_px", 0.1}, {"views", nlohmann::json::array()}};
  cal["provenance"] = {{"method", "sweep"}};
  return cal;
}

TEST(RigConfig, CalibrationFromAFileRelativeToTheRigConfig) {
  const CalibrationFileRig r("good", SweepFile());
  RigConfig c;
  const Status s = LoadRigConfig(r.rig, c);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_DOUBLE_EQ(c.calibration.camera.fx, 905.5);
  EXPECT_EQ(c.calibration.lasers.size(), 2u);
  // What a capture records stands alone: the file's content in place of its name.
  ASSERT_TRUE(c.source["calibration"].is_object());
  EXPECT_DOUBLE_EQ(c.source["calibration"]["camera"]["intrinsics"]["fx"].get<double>(), 905.5);
  EXPECT_DOUBLE_EQ(c.calibration.ToJson()["camera"]["intrinsics"]["fx"].get<double>(), 905.5);
}

TEST(RigConfig, MissingCalibrationFileIsNamed) {
  const CalibrationFileRig r("missing", nullptr);
  RigConfig c;
  const Status s = LoadRigConfig(r.rig, c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("$.calibration"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(r.cal), std::string::npos) << s.message();
}

TEST(RigConfig, BadFieldInsideTheCalibrationFileNamesFileAndPath) {
  nlohmann::json cal = SweepFile();
  cal["camera"]["intrinsics"]["fx"] = -3;
  cal["lasers"][1]["plane_cam"] = {0, 0, 0, 1};
  const CalibrationFileRig r("bad", cal);
  RigConfig c;
  const Status s = LoadRigConfig(r.rig, c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(r.cal + ": $.camera.intrinsics.fx"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(r.cal + ": $.lasers[1].plane_cam"), std::string::npos) << s.message();
}

TEST(RigConfig, CalibrationFileRejectsUnknownKeys) {
  nlohmann::json cal = SweepFile();
  cal["provenanse"] = nlohmann::json::object();
  const CalibrationFileRig r("unknown", cal);
  RigConfig c;
  const Status s = LoadRigConfig(r.rig, c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(r.cal + ": $.provenanse"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace er
