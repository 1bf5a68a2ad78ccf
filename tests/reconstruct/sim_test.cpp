// The reconstruct stage on the simulated rig's scans (hal/sim scene, true mesh known): two scans
// registered from a 10 degree wrong prior, and a mesh from a small capture stored as a dataset,
// scored against the true surface in the rig's world frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common/dataset.h"
#include "host/import/range_dataset.h"
#include "host/reconstruct/dataset_scans.h"
#include "host/reconstruct/truth_score.h"
#include "tests/reconstruct/sim_scans.h"

namespace er {
namespace {

#define REQUIRE_SCENE(rig)                                             \
  if (!(rig).scene) GTEST_SKIP() << "no sim scene: " << (rig).status.ToString()

void ExpectPoseNear(const Pose3& ours, const Pose3& truth, double max_deg, double max_mm,
                    const std::string& what) {
  const double deg = RotationAngleDeg(truth.inverse() * ours);
  const double mm = (ours.translation() - truth.translation()).norm() * 1e3;
  std::printf("%s: rotation error %.4f deg, translation error %.4f mm\n", what.c_str(), deg, mm);
  EXPECT_LT(deg, max_deg) << what;
  EXPECT_LT(mm, max_mm) << what;
}

TEST(SimReconstructTest, TwoScansRegisterFromATenDegreeWrongPrior) {
  const test::SimRig& rig = test::GetSimRig();
  REQUIRE_SCENE(rig);
  const double true_angle = 40.0, prior_angle = 50.0;
  ScanCloudOptions so;
  so.perspective = true;
  std::vector<ScanCloud> clouds;
  for (double a : {0.0, true_angle})
    clouds.push_back(MakeScanCloud(test::SimScanAt(rig, a, 11 + unsigned(a)), so));
  RegistrationOptions o;  // the axis from the calibration, as reconstruct takes it
  const Pose3& sft = rig.config.calibration.scanner_from_table;
  o.axis = sft.linear().col(2);
  o.axis_point = sft.translation();
  o.try_axis_flip = false;
  const RegistrationResult r = RegisterScans(clouds, {0.0, prior_angle}, o);
  ASSERT_EQ(r.world_from_scan.size(), 2u);
  const Pose3 truth = test::SimScannerFromWorld(rig, 0.0) *
                      test::SimScannerFromWorld(rig, true_angle).inverse();
  const Pose3 prior = test::SimScannerFromWorld(rig, 0.0) *
                      test::SimScannerFromWorld(rig, prior_angle).inverse();
  EXPECT_GT(RotationAngleDeg(prior.inverse() * truth), 9.9);  // the prior is 10 degrees off
  ExpectPoseNear(r.world_from_scan[1], truth, 0.15, 0.5, "sim scan at 40 deg from a 50 deg prior");
  // The coarse sweep lands on the grid offset nearest the 10 degree error (prior - true).
  EXPECT_NEAR(r.offsets_deg[1], prior_angle - true_angle, 4.01);
}

// Scans with no angle at all (the calibration's axis unused): placed by global registration and
// refined, against the simulator's true poses; a tagged angle 40 degrees off is caught by the
// check, reported and not trusted.
TEST(SimReconstructTest, ScansWithoutAnglesAndAWrongTagRegisterGlobally) {
  const test::SimRig& rig = test::GetSimRig();
  REQUIRE_SCENE(rig);
  const std::vector<double> truth_deg{0.0, 45.0, 90.0, 135.0};
  ScanCloudOptions so;
  so.perspective = true;
  std::vector<ScanCloud> clouds;
  for (double a : truth_deg)
    clouds.push_back(MakeScanCloud(test::SimScanAt(rig, a, 31 + unsigned(a)), so));
  auto check = [&](const RegistrationResult& r, const std::string& what) {
    for (std::size_t i = 1; i < truth_deg.size(); ++i) {
      const Pose3 truth = test::SimScannerFromWorld(rig, 0.0) *
                          test::SimScannerFromWorld(rig, truth_deg[i]).inverse();
      ExpectPoseNear(r.world_from_scan[i], truth, 0.2, 0.5,
                     what + ", scan at " + std::to_string(int(truth_deg[i])) + " deg");
      EXPECT_EQ(r.scans[i].placement, ScanPlacement::kGlobal) << what << " scan " << i;
    }
  };
  const double nan = std::nan("");
  check(RegisterScans(clouds, {nan, nan, nan, nan}, RegistrationOptions{}), "no angles");

  // The tags as a rig gives them, scan 2's 40 degrees off (a table that slipped).
  RegistrationOptions o;
  const Pose3& sft = rig.config.calibration.scanner_from_table;
  o.axis = sft.linear().col(2);
  o.axis_point = sft.translation();
  o.try_axis_flip = false;
  const RegistrationResult r = RegisterScans(clouds, {0.0, 45.0, 130.0, 135.0}, o);
  EXPECT_FALSE(r.axis_reversed);
  EXPECT_TRUE(r.scans[2].prior_rejected);
  EXPECT_EQ(r.scans[2].placement, ScanPlacement::kGlobal);
  for (int i : {1, 3}) {
    EXPECT_FALSE(r.scans[i].prior_rejected) << i;
    EXPECT_EQ(r.scans[i].placement, ScanPlacement::kTaggedPrior) << i;
  }
  int contradicted = 0;
  for (const PriorCheck& c : r.prior_checks) {
    std::printf("check %d-%d: %.1f deg, overlap %.2f, RMS %.3f mm, %s\n", c.source, c.target,
                c.disagreement_deg, c.global_overlap, c.global_rms * 1e3,
                !c.confident ? "not confident" : c.contradicts ? "contradicts" : "agrees");
    contradicted += c.contradicts;
  }
  EXPECT_EQ(contradicted, 2);  // 45-130 and 130-135
  const Pose3 truth2 = test::SimScannerFromWorld(rig, 0.0) *
                       test::SimScannerFromWorld(rig, 90.0).inverse();
  ExpectPoseNear(r.world_from_scan[2], truth2, 0.2, 0.5, "scan at 90 deg tagged 130");
}

// Six scans 60 degrees apart overlap little: a coarse ICP that slid off its prior onto sides
// already placed used to misregister the 180 and 240 degree scans (68 and 85 degrees off);
// register_scans.h's max_coarse_turn_deg now rejects such fits.
TEST(SimReconstructTest, MeshFromASmallCaptureIsWithinTolerance) {
  const test::SimRig& rig = test::GetSimRig();
  REQUIRE_SCENE(rig);
  test::TempDir tmp;
  const std::string dir = tmp.path() + "/capture";
  // Six scans 60 degrees apart; the tags carry the table angle a rig would measure.
  std::vector<ImportedScan> scans;
  for (int i = 0; i < 6; ++i) {
    const RangeScan scan = test::SimScanAt(rig, 60.0 * i, 100 + i);
    ImportedScan s;
    s.source = "sim-" + std::to_string(i);
    s.bytes = RangeScanPlyBytes(scan);
    s.pixel_format = kRangeGridFormat;
    s.width = scan.cols;
    s.height = scan.rows;
    s.angle_deg = 60.0 * i;
    scans.push_back(std::move(s));
  }
  const nlohmann::json calib = rig.config.calibration.ToJson();
  WriteRangeDataset(dir, "sim-test", scans, {{"format", "sim-test"}}, &calib);

  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  EXPECT_TRUE(d.problems.empty()) << d.problems.front();
  ReconstructOptions o;
  o.surface.triangles = 5000;
  const DatasetScans in = LoadDatasetScans(d, o);
  EXPECT_EQ(in.axis_source, "calibration");
  EXPECT_TRUE(o.scan.perspective);
  ASSERT_TRUE(in.world_from_first.has_value());
  ReconstructResult r = ReconstructClouds(in.clouds, in.angles_deg, o, in.seconds);
  ToDatasetWorld(in, r);
  EXPECT_EQ(DatasetRegistrationJson(in, r)["world"], "table");
  for (int i = 0; i < 6; ++i)
    ExpectPoseNear(r.registration.world_from_scan[i],
                   test::SimScannerFromWorld(rig, 60.0 * i).inverse(), 0.2, 1.0,
                   "world_from_scan " + std::to_string(i));

  TruthScoreOptions so;
  so.floor << 0.0, 0.0, 1.0, 0.0;  // the rig's world: the table top, the face no scan sees
  const TruthScore ts = ScoreAgainstTruth(r.mesh, rig.scene->Mesh(), so);
  const double pct = 100.0 * ts.ours_to_truth.mean / ts.diagonal_m;
  std::printf("6 sim scans: %zu triangles in %.1f s; mesh to truth mean %.3f mm (%.3f %% of "
              "%.1f mm), p95 %.3f mm; truth to mesh mean %.3f mm, p95 %.3f mm, %.2f %% within "
              "%.1f mm\n",
              r.mesh.faces.size(), r.seconds, ts.ours_to_truth.mean * 1e3, pct,
              ts.diagonal_m * 1e3, ts.ours_to_truth.p95 * 1e3, ts.truth_to_ours.mean * 1e3,
              ts.truth_to_ours.p95 * 1e3, 100 * ts.truth_covered, ts.near_m * 1e3);
  EXPECT_LE(pct, 0.5);
  EXPECT_LE(100.0 * ts.truth_to_ours.mean / ts.diagonal_m, 1.0);
  EXPECT_FALSE(r.mesh.normals.empty());
  EXPECT_FALSE(r.mesh.reflectance.empty());  // the sim scanner returns reflectance
  EXPECT_TRUE(r.surface.edge_manifold);

  // The same scans give the same mesh, bit for bit (ReconstructOptions::deterministic).
  ReconstructResult again = ReconstructClouds(in.clouds, in.angles_deg, o, in.seconds);
  ToDatasetWorld(in, again);
  ASSERT_EQ(again.mesh.faces.size(), r.mesh.faces.size());
  ASSERT_EQ(again.mesh.vertices.size(), r.mesh.vertices.size());
  EXPECT_TRUE(again.mesh.faces == r.mesh.faces);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < r.mesh.vertices.size(); ++i)
    moved += again.mesh.vertices[i] != r.mesh.vertices[i] ? 1 : 0;
  EXPECT_EQ(moved, 0u);
}

}  // namespace
}  // namespace er
