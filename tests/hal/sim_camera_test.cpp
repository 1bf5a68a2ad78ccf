// The simulated camera and range scanner on a SimWorld with a virtual clock: what they render
// follows the table's true angle and the lights on the chip, frames get realistic timestamps,
// and the ground truth they record matches what they rendered.
#include "hal/sim/sim_camera.h"
#include "hal/sim/sim_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "common/rig_config.h"
#include "hal/sim/sim_range_scanner.h"
#include "hal/sim/sim_world.h"
#include "tests/hal/sim_rig_config.h"

namespace er::hal::sim {
namespace {

RigConfig SmallConfig() {
  RigConfig c = test::PerfectMechanicsConfig();
  Intrinsics& k = c.calibration.camera;
  const double f = 160.0 / k.width;
  k = {160, 120, k.fx * f, k.fy * f, k.cx * f, k.cy * f};
  c.camera.width = 160;
  c.camera.height = 120;
  c.sim.supersample = 1;
  c.range_scanner.rows = 60;  // a quarter of the calibrated grid each way
  c.range_scanner.cols = 80;
  return c;
}

CameraSettings Settings(const RigConfig& c) {
  CameraSettings s;
  s.width = c.camera.width;
  s.height = c.camera.height;
  s.exposure_us = c.camera.exposure_us;
  s.gain = c.camera.gain;
  return s;
}

double Mean(const std::vector<std::uint8_t>& a) {
  return std::accumulate(a.begin(), a.end(), 0.0) / a.size();
}

nlohmann::json AttachmentJson(Device& d, const std::string& name) {
  for (const Attachment& a : d.Attachments())
    if (a.name == name) return nlohmann::json::parse(a.bytes.begin(), a.bytes.end());
  ADD_FAILURE() << "no attachment " << name;
  return {};
}

Pose3 PoseOf(const nlohmann::json& j) {
  Pose3 p;
  EXPECT_TRUE(PoseFromJson(j, p, "pose").ok());
  return p;
}

struct Rig {
  explicit Rig(RigConfig c) : config(std::move(c)), world(config, clock) {
    EXPECT_TRUE(world.scene_status.ok()) << world.scene_status.ToString();
  }
  // Turns the table by driving its STEP/DIR/ENABLE lines as the stepper driver would.
  void Turn(double degrees) {
    std::unique_ptr<DigitalOutput> step, dir, enable;
    ASSERT_TRUE(world.OpenOutput(config.turntable.step_line, step).ok());
    ASSERT_TRUE(world.OpenOutput(config.turntable.dir_line, dir).ok());
    ASSERT_TRUE(world.OpenOutput(config.turntable.enable_line, enable).ok());
    const TurntableConfig& t = config.turntable;
    const long long pulses = std::llround(std::abs(degrees) * t.steps_per_rev * t.microsteps * t.gear_ratio / 360);
    ASSERT_TRUE(enable->Set(true).ok());
    ASSERT_TRUE(dir->Set(degrees > 0).ok());
    for (long long i = 0; i < pulses; ++i) {
      clock.Advance(Ms(0.5));
      ASSERT_TRUE(step->Set(true).ok());
      ASSERT_TRUE(step->Set(false).ok());
    }
  }
  RigConfig config;
  VirtualClock clock;
  SimWorld world;
};

// Skips (rather than fails) in a build configured without the renderer.
class SimCameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::shared_ptr<const Scene> scene;
    if (MakeScene(SmallConfig(), scene).code() == Code::kUnsupported) GTEST_SKIP() << "built without Embree";
  }
};
using SimRangeScannerTest = SimCameraTest;

TEST_F(SimCameraTest, RefusesWhatItCannotDo) {
  Rig rig(SmallConfig());
  SimCamera cam(rig.world);
  CameraSettings s = Settings(rig.config);
  s.width = 320;
  EXPECT_EQ(cam.Configure(s).code(), Code::kUnsupported);
  s = Settings(rig.config);
  s.pixel_format = "MJPG";
  EXPECT_EQ(cam.Configure(s).code(), Code::kUnsupported);
  s = Settings(rig.config);
  s.gain = 0;
  EXPECT_EQ(cam.Configure(s).code(), Code::kInvalidArgument);
  EXPECT_TRUE(cam.Configure(Settings(rig.config)).ok());
  CameraFrame f;
  EXPECT_FALSE(cam.Capture(f, Ms(100)).ok());  // not started
}

TEST_F(SimCameraTest, FramesAreTimedAt30FpsAndRecordTheirTruePose) {
  Rig rig(SmallConfig());
  SimCamera cam(rig.world);
  ASSERT_TRUE(cam.Configure(Settings(rig.config)).ok());
  ASSERT_TRUE(cam.Start().ok());
  const Nanos t0 = rig.clock.Now();
  CameraFrame a, b;
  ASSERT_TRUE(cam.Capture(a, Ms(2000)).ok());
  ASSERT_TRUE(cam.Capture(b, Ms(2000)).ok());
  EXPECT_EQ(a.width, 160);
  EXPECT_EQ(a.height, 120);
  EXPECT_EQ(a.pixel_format, "RGB24");
  ASSERT_EQ(a.data.size(), 160u * 120 * 3);
  EXPECT_EQ(a.exposure_start_ns, t0);
  EXPECT_EQ(b.sequence, a.sequence + 1);
  EXPECT_NEAR(static_cast<double>(b.exposure_start_ns - a.exposure_start_ns), 1e9 / 30, 1e3);
  // The call returns at the end of the exposure.
  EXPECT_EQ(rig.clock.Now(), b.exposure_start_ns + static_cast<Nanos>(rig.config.camera.exposure_us * 1e3));
  EXPECT_GT(Mean(a.data), 1.0);  // the object is there even with every light off (ambient)

  const nlohmann::json truth = AttachmentJson(cam, "ground_truth/camera_truth.json");
  ASSERT_EQ(truth["frames"].size(), 2u);
  const auto& f1 = truth["frames"][1];
  EXPECT_EQ(f1["capture_ns"].get<Nanos>(), b.exposure_start_ns);
  EXPECT_NEAR(f1["table_angle_deg"].get<double>(), 0.0, 1e-9);
  // The truth is the true camera pose, not the (deliberately off) recorded calibration.
  const Pose3 expected = TrueCamFromTable(rig.config) * TableFromWorld(0);
  EXPECT_TRUE(PoseOf(f1["cam_from_world"]).isApprox(expected, 1e-9));
  EXPECT_EQ(f1["intrinsics"]["width"].get<int>(), 160);
  EXPECT_TRUE(f1["lights_on"].empty());

  bool has_mesh = false;
  for (const Attachment& att : cam.Attachments())
    if (att.name == "ground_truth/mesh.ply") {
      has_mesh = true;
      const std::string head(att.bytes.begin(), att.bytes.begin() + std::min<std::size_t>(400, att.bytes.size()));
      EXPECT_EQ(head.rfind("ply\n", 0), 0u);
      EXPECT_NE(head.find("element vertex " + std::to_string(rig.world.scene->Mesh().vertices.size())),
                std::string::npos);
      EXPECT_NE(head.find("reflectance"), std::string::npos);
    }
  EXPECT_TRUE(has_mesh);
}

TEST_F(SimCameraTest, RendersTheLightsOnTheChipAndTheTrueTableAngle) {
  Rig rig(SmallConfig());
  SimCamera cam(rig.world);
  ASSERT_TRUE(cam.Configure(Settings(rig.config)).ok());
  ASSERT_TRUE(cam.Start().ok());
  CameraFrame dark, lit, turned;
  ASSERT_TRUE(cam.Capture(dark, Ms(2000)).ok());
  std::unique_ptr<DigitalOutput> light0;
  ASSERT_TRUE(rig.world.OpenOutput("light0", light0).ok());
  ASSERT_TRUE(light0->Set(true).ok());
  ASSERT_TRUE(cam.Capture(lit, Ms(2000)).ok());
  EXPECT_GT(Mean(lit.data), Mean(dark.data) + 2);

  rig.Turn(30);
  rig.clock.Advance(Ms(1000));  // settled
  ASSERT_TRUE(cam.Capture(turned, Ms(2000)).ok());
  const nlohmann::json truth = AttachmentJson(cam, "ground_truth/camera_truth.json");
  ASSERT_EQ(truth["frames"].size(), 3u);
  EXPECT_EQ(truth["frames"][1]["lights_on"], nlohmann::json::array({0}));
  const double angle = truth["frames"][2]["table_angle_deg"].get<double>();
  EXPECT_NEAR(angle, rig.world.table.TrueAngleAt(turned.exposure_start_ns), 1e-9);
  EXPECT_NEAR(angle, 30.0, 0.05);
  EXPECT_TRUE(PoseOf(truth["frames"][2]["cam_from_world"])
                  .isApprox(TrueCamFromTable(rig.config) * TableFromWorld(angle), 1e-9));

  // The frame is the scene rendered at that pose: render it again through the scene directly.
  RenderRequest req;
  req.table_from_world = TableFromWorld(angle);
  req.cam_from_world = TrueCamFromTable(rig.config) * req.table_from_world;
  req.intrinsics = rig.config.calibration.camera;
  req.lights_on = {0};
  req.noise_sigma = rig.config.sim.camera_noise_sigma;
  req.noise_seed = 0;  // another noise draw than the camera's
  req.supersample = rig.config.sim.supersample;
  const auto again = rig.world.scene->RenderColour(req);
  double diff = 0;
  for (std::size_t i = 0; i < again.size(); ++i) diff += std::abs(int(again[i]) - int(turned.data[i]));
  EXPECT_LT(diff / again.size(), 1.5);  // only the noise differs
  double moved = 0;
  for (std::size_t i = 0; i < again.size(); ++i) moved += std::abs(int(lit.data[i]) - int(turned.data[i]));
  EXPECT_GT(moved / again.size(), 3.0);
}

TEST_F(SimCameraTest, UsesTheTruePoseWhenItDiffersFromTheCalibration) {
  RigConfig c = SmallConfig();
  const Pose3 nudge = PoseFromRotVec(Vec3(0.01, -0.02, 0.005), Vec3(0.003, -0.002, 0.004));
  c.sim.true_cam_from_table = nudge * c.calibration.cam_from_table;
  Rig rig(c);
  SimCamera cam(rig.world);
  ASSERT_TRUE(cam.Start().ok());
  CameraFrame f;
  ASSERT_TRUE(cam.Capture(f, Ms(2000)).ok());
  const nlohmann::json truth = AttachmentJson(cam, "ground_truth/camera_truth.json");
  EXPECT_TRUE(PoseOf(truth["frames"][0]["cam_from_world"]).isApprox(*c.sim.true_cam_from_table, 1e-9));
}

TEST_F(SimCameraTest, InjectedTimeoutsSleepTheTimeoutThenRecover) {
  Rig rig(SmallConfig());
  SimCamera cam(rig.world);
  ASSERT_TRUE(cam.Start().ok());
  cam.InjectTimeouts(2);
  CameraFrame f;
  const Nanos t0 = rig.clock.Now();
  EXPECT_EQ(cam.Capture(f, Ms(500)).code(), Code::kTimeout);
  EXPECT_EQ(rig.clock.Now(), t0 + Ms(500));
  EXPECT_EQ(cam.Capture(f, Ms(500)).code(), Code::kTimeout);
  ASSERT_TRUE(cam.Capture(f, Ms(500)).ok());
  EXPECT_EQ(f.sequence, 0);
  EXPECT_EQ(f.exposure_start_ns, t0 + Ms(1000));
}

TEST_F(SimRangeScannerTest, SwitchesItsLaserScansAndRecordsTheTruth) {
  Rig rig(SmallConfig());
  const int laser_offset = rig.config.lines.at(rig.config.range_scanner.lasers.front()).offset;
  std::vector<std::pair<bool, Nanos>> laser;
  rig.world.chip.Listen(laser_offset, [&](bool v, Nanos t) { laser.emplace_back(v, t); });
  SimRangeScanner scanner(rig.world);
  const Nanos t0 = rig.clock.Now();
  std::vector<RangeCapture> caps;
  ASSERT_TRUE(scanner.Scan(caps).ok());
  ASSERT_EQ(caps.size(), 1u);
  const RangeCapture& cap = caps.front();
  EXPECT_EQ(cap.laser, rig.config.range_scanner.lasers.front());
  EXPECT_EQ(cap.capture_ns, t0);
  EXPECT_GE(rig.clock.Now(), t0 + Ms(100));  // a sweep takes time
  EXPECT_FALSE(rig.world.AnyLaserOn());
  ASSERT_GE(laser.size(), 2u);
  EXPECT_NE(laser.front().first, laser.back().first);  // on, then off again
  EXPECT_EQ(laser.front().second, t0);
  EXPECT_EQ(cap.scan.rows, 60);
  EXPECT_EQ(cap.scan.cols, 80);
  EXPECT_GT(cap.scan.ValidCount(), 60u * 80 / 20);

  const nlohmann::json truth = AttachmentJson(scanner, "ground_truth/scanner_truth.json");
  ASSERT_EQ(truth["scans"].size(), 1u);
  const Pose3 scanner_from_world = PoseOf(truth["scans"][0]["scanner_from_world"]);
  EXPECT_TRUE(scanner_from_world.isApprox(rig.config.calibration.scanner_from_table * TableFromWorld(0), 1e-9));
  EXPECT_EQ(truth["scans"][0]["intrinsics"]["width"].get<int>(), 80);
  // Every point, back in the world frame, is on the object (inside its bounding box).
  const Pose3 world_from_scanner = scanner_from_world.inverse();
  for (std::size_t i = 0; i < cap.scan.points.size(); ++i) {
    if (!cap.scan.valid[i]) continue;
    const Vec3 p = world_from_scanner * cap.scan.points[i].cast<double>();
    EXPECT_GT(p.z(), -0.002);
    EXPECT_LT(p.z(), 0.21);
    EXPECT_LT(std::hypot(p.x(), p.y()), 0.15);
  }
}

}  // namespace
}  // namespace er::hal::sim
