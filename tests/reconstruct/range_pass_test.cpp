// The choice of reconstruction by the range pass's shape (host/reconstruct/range_pass.h), and a
// line-laser pass stored as a dataset, through the table and through `etex reconstruct`.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "common/dataset.h"
#include "common/json_reader.h"
#include "common/mesh.h"
#include "hal/sim/sim_calibration.h"
#include "host/import/range_dataset.h"
#include "host/reconstruct/profile_frame.h"
#include "host/reconstruct/range_pass.h"
#include "host/reconstruct/truth_score.h"
#include "tests/reconstruct/sim_scans.h"
#include "tests/support/laser_profiles.h"

namespace er {
namespace {

ImportedScan Frame(const std::string& format, double angle, const std::string& laser = "") {
  ImportedScan s;
  s.source = "test";
  s.bytes = {1, 2, 3};
  s.pixel_format = format;
  s.width = laser.empty() ? 4 : 1;
  s.height = 4;
  s.angle_deg = angle;
  s.laser = laser;
  return s;
}

// A profile as the line-laser driver records it: one column, an entry per image row.
ImportedScan ProfileFrame(const LaserProfile& p, const std::string& laser, int rows) {
  RangeScan scan;
  scan.Resize(rows, 1);
  for (std::size_t i = 0; i < p.points_cam.size() && static_cast<int>(i) < rows; ++i) {
    const std::size_t r = i * rows / std::max<std::size_t>(1, p.points_cam.size());
    scan.points[r] = p.points_cam[i].cast<float>();
    scan.reflectance[r] = p.intensity.empty() ? 0.0f : p.intensity[i];
    scan.valid[r] = 1;
  }
  ImportedScan s = Frame("PLY", p.angle_deg, laser);
  s.bytes = RangeScanPlyBytes(scan);
  s.height = rows;
  return s;
}

Dataset Open(const std::string& dir) {
  Dataset d;
  EXPECT_TRUE(OpenDataset(dir, d).ok());
  return d;
}

TEST(RangePassTest, TheFramesFormatPicksTheKind) {
  test::TempDir tmp;
  WriteRangeDataset(tmp.path() + "/grid", "g", {Frame("PLY", 0), Frame("PLY", 30)},
                    {{"format", "test"}});
  EXPECT_STREQ(RangePassKindOf(Open(tmp.path() + "/grid")).Name(), "grid");
  WriteRangeDataset(tmp.path() + "/mesh", "m", {Frame("PLY-MESH", 0)}, {{"format", "test"}});
  EXPECT_STREQ(RangePassKindOf(Open(tmp.path() + "/mesh")).Name(), "grid");
  WriteRangeDataset(tmp.path() + "/laser", "l",
                    {Frame("PLY", 0, "laser_left"), Frame("PLY", 0, "laser_right")},
                    {{"format", "test"}});
  EXPECT_STREQ(RangePassKindOf(Open(tmp.path() + "/laser")).Name(), "line-laser");
}

TEST(RangePassTest, UnknownAndMixedFormatsAreRefusedByName) {
  test::TempDir tmp;
  WriteRangeDataset(tmp.path() + "/odd", "o", {Frame("TIFF", 0)}, {{"format", "test"}});
  try {
    RangePassKindOf(Open(tmp.path() + "/odd"));
    ADD_FAILURE() << "an unknown format was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"TIFF\""), std::string::npos) << e.what();
  }
  WriteRangeDataset(tmp.path() + "/mixed", "x", {Frame("PLY", 0), Frame("PLY", 0, "laser_left")},
                    {{"format", "test"}});
  try {
    RangePassKindOf(Open(tmp.path() + "/mixed"));
    ADD_FAILURE() << "a mixed pass was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("seq 2"), std::string::npos) << e.what();
  }
}

TEST(RangePassTest, ProfileFrameKeepsPointsIntensityAngleAndLaser) {
  test::TempDir tmp;
  LaserProfile p;
  p.points_cam = {{0.01, -0.02, 0.6}, {0.011, -0.019, 0.61}};
  p.intensity = {0.25f, 0.75f};
  p.angle_deg = 12.5;
  const ImportedScan s = ProfileFrame(p, "laser_right", 480);
  WriteRangeDataset(tmp.path() + "/d", "p", {s}, {{"format", "test"}});
  const Dataset d = Open(tmp.path() + "/d");
  ASSERT_TRUE(IsProfileFrame(*d.Frames(Pass::kRange)[0]));
  const LaserProfile q = ReadProfileFrame(d, *d.Frames(Pass::kRange)[0], 1);
  EXPECT_DOUBLE_EQ(q.angle_deg, 12.5);
  EXPECT_EQ(q.laser, 1);
  ASSERT_EQ(q.points_cam.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT((q.points_cam[i] - p.points_cam[i]).norm(), 1e-7);  // stored as float
    EXPECT_FLOAT_EQ(q.intensity[i], p.intensity[i]);
  }
}

// 200 stops of 1.8 degrees, written as a rig would store them, reconstructed by `etex
// reconstruct` (the table picks the line-laser kind) and scored with --truth.
TEST(RangePassTest, EtexReconstructsALineLaserDataset) {
  const test::SimRig& sim = test::GetSimRig();
  if (!sim.scene) GTEST_SKIP() << "no sim scene: " << sim.status.ToString();
  const std::string etex = std::string(ER_BIN_DIR) + "/etex";
  if (!std::ifstream(etex)) GTEST_SKIP() << "etex is not built: " << etex;
  std::unique_ptr<RayCaster> rc;
  ASSERT_TRUE(RayCaster::Create(sim.scene->Mesh(), rc).ok());
  const Intrinsics cam = hal::sim::TrueCamera(sim.config);
  const Pose3 cam_from_table = hal::sim::TrueCamFromTable(sim.config);
  test::ProfileSimOptions po;
  po.stops = 200;
  po.step_deg = 1.8;
  const auto profiles = test::SimulateProfiles(sim.scene->Mesh(), *rc, cam, cam_from_table,
                                               test::LasersBesideCamera(cam_from_table, 30.0), po);
  std::vector<ImportedScan> frames;
  for (const LaserProfile& p : profiles)
    frames.push_back(ProfileFrame(p, p.laser == 0 ? "laser_left" : "laser_right", cam.height));
  // The calibration a perfect `etex calibrate` would give: the camera the stripes were seen by,
  // which is a line-laser rig's scanner.
  CalibrationConfig calib = sim.config.calibration;
  calib.cam_from_table = cam_from_table;
  calib.scanner_from_table = cam_from_table;
  const nlohmann::json cj = calib.ToJson();
  test::TempDir tmp;
  const std::string dir = tmp.path() + "/capture";
  WriteRangeDataset(dir, "laser-test", frames, {{"format", "sim-line-laser"}}, &cj);
  const std::string truth = tmp.path() + "/truth.ply";
  ASSERT_TRUE(WriteMeshPly(truth, sim.scene->Mesh()).ok());
  const std::string cmd = etex + " reconstruct " + dir + " --truth " + truth +
                          " --log-level warn > " + tmp.path() + "/out.txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  nlohmann::json report;
  ASSERT_TRUE(ReadJsonFile(dir + "/etex/reconstruct.json", report).ok());
  EXPECT_EQ(report["range_pass"], "line-laser");
  EXPECT_EQ(report["world"], "table");
  EXPECT_EQ(report["profiles"], 400);
  EXPECT_TRUE(report["mesh"]["watertight"].get<bool>());
  const auto& t = report["truth"];
  std::printf("etex on 200 stops x 2 lasers: ours to truth mean %.3f mm, p95 %.3f mm; truth to "
              "ours mean %.3f mm, %.2f %% within 0.5 mm\n",
              t["mean_m"].get<double>() * 1e3, t["p95_m"].get<double>() * 1e3,
              t["truth_to_ours"]["mean_m"].get<double>() * 1e3,
              100 * t["truth_covered"].get<double>());
  // Half the stops of line_laser_test.cpp's pass, about the same figures (there: 0.42 mm,
  // 81 %). At 4 degrees (90 stops) profiles are 5.6 mm apart 8 cm from the axis, wider than
  // the normals' 4 mm neighbourhoods, and the mesh falls apart (1.6 mm, not closed).
  EXPECT_LE(t["mean_m"].get<double>(), 0.5e-3);
  EXPECT_GE(t["truth_covered"].get<double>(), 0.78);
  TriMesh mesh;
  ASSERT_TRUE(ReadMeshPly(dir + "/etex/mesh.ply", mesh).ok());
  EXPECT_FALSE(mesh.reflectance.empty());
}

}  // namespace
}  // namespace er
