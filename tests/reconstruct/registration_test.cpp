// Registration from a wrong table-angle prior, on synthetic scans with a known pose and on two
// real bunny scans against the lab's alignment.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "host/reconstruct/register_scans.h"
#include "host/reconstruct/stanford_conf.h"
#include "tests/reconstruct/synthetic_scan.h"

namespace er {
namespace {

void ExpectNear(const Pose3& ours, const Pose3& truth, double max_deg, double max_mm,
                const char* what) {
  const double deg = RotationAngleDeg(truth.inverse() * ours);
  const double mm = (ours.translation() - truth.translation()).norm() * 1e3;
  std::printf("%s: rotation error %.4f deg, translation error %.4f mm\n", what, deg, mm);
  EXPECT_LT(deg, max_deg) << what;
  EXPECT_LT(mm, max_mm) << what;
}

TEST(RegistrationTest, TwoSyntheticScansFromATenDegreeWrongPrior) {
  const Eigen::Vector3d centre(0.012, 0.0, -0.008);  // table axis off the scan origin
  const double true_angle = 40.0, prior_angle = 50.0;
  std::vector<ScanCloud> clouds;
  for (double a : {0.0, true_angle})
    clouds.push_back(MakeScanCloud(test::ScanAt(a, centre, 5e-5, unsigned(a) + 1),
                                   ScanCloudOptions{}));
  RegistrationOptions o;  // centre unknown, axis sign tested
  const RegistrationResult r = RegisterScans(clouds, {0.0, prior_angle}, o);
  ASSERT_EQ(r.world_from_scan.size(), 2u);
  EXPECT_TRUE(r.world_from_scan[0].isApprox(Pose3::Identity()));
  // The prior alone is 10 degrees off.
  EXPECT_GT(RotationAngleDeg(test::WorldFromScan(prior_angle, centre).inverse() *
                             test::WorldFromScan(true_angle, centre)),
            9.9);
  ExpectNear(r.world_from_scan[1], test::WorldFromScan(true_angle, centre), 0.1, 0.2,
             "synthetic 40 deg scan from a 50 deg prior");
  ASSERT_FALSE(r.pairs.empty());
  std::printf("pair RMS %.4f mm, overlap %.2f, %.1f s\n", r.pairs[0].rms * 1e3,
              r.pairs[0].overlap, r.seconds);
  EXPECT_LT(r.pairs[0].rms, 0.00015);  // 0.05 mm noise on each scan
  std::printf("estimated axis (%.4f, %.4f, %.4f), turn %.3f deg\n", r.axis.x(), r.axis.y(),
              r.axis.z(), r.turn_deg[1]);
  EXPECT_GT(r.axis.dot(-Eigen::Vector3d::UnitY()), 0.9999);
  EXPECT_NEAR(r.turn_deg[1], -true_angle, 0.1);
}

TEST(RegistrationTest, WrongAxisSignGuessIsCorrected) {
  const Eigen::Vector3d centre(0.0, 0.0, 0.0);
  std::vector<ScanCloud> clouds;
  for (double a : {0.0, 30.0})
    clouds.push_back(MakeScanCloud(test::ScanAt(a, centre), ScanCloudOptions{}));
  RegistrationOptions o;
  o.axis = Eigen::Vector3d::UnitY();  // the wrong sign
  const RegistrationResult r = RegisterScans(clouds, {0.0, 30.0}, o);
  EXPECT_GT(r.axis.dot(-Eigen::Vector3d::UnitY()), 0.99);
  ExpectNear(r.world_from_scan[1], test::WorldFromScan(30.0, centre), 0.1, 0.2,
             "synthetic 30 deg scan, axis sign guessed wrong");
}

TEST(RegistrationTest, BunnyPairFromNominalAngles) {
  const std::string dir = std::string(ER_SHARED_DATA_DIR) + "/bunny";
  if (!std::filesystem::exists(dir + "/bun.conf")) GTEST_SKIP() << "no bunny data in " << dir;
  std::vector<ScanCloud> clouds;
  for (const char* f : {"bun000.ply", "bun045.ply"}) {
    RangeScan s;
    ASSERT_TRUE(ReadRangeScanPly(dir + "/" + f, s).ok());
    clouds.push_back(MakeScanCloud(s, ScanCloudOptions{}));
  }
  std::vector<StanfordConfScan> conf;
  ASSERT_TRUE(ReadStanfordConf(dir + "/bun.conf", conf).ok());
  std::map<std::string, Pose3> lab;
  for (const auto& c : conf) lab[c.file] = c.world_from_scan;
  const Pose3 truth = lab.at("bun000.ply").inverse() * lab.at("bun045.ply");
  std::printf("bun045: lab angle %.2f deg against the nominal 45\n", RotationAngleDeg(truth));
  const RegistrationResult r = RegisterScans(clouds, {0.0, 45.0}, RegistrationOptions{});
  ExpectNear(r.world_from_scan[1], truth, 0.3, 1.0, "bun045 onto bun000");
}

// A scan of another object, without an angle, joins no scan confidently: it is named
// unregistered and left out, and the bunny scans still register.
TEST(RegistrationTest, AScanOfSomethingElseIsLeftOut) {
  const std::string dir = std::string(ER_SHARED_DATA_DIR) + "/bunny";
  if (!std::filesystem::exists(dir + "/bun.conf")) GTEST_SKIP() << "no bunny data in " << dir;
  std::vector<ScanCloud> clouds;
  for (const char* f : {"bun000.ply", "bun045.ply"}) {
    RangeScan s;
    ASSERT_TRUE(ReadRangeScanPly(dir + "/" + f, s).ok());
    clouds.push_back(MakeScanCloud(s, ScanCloudOptions{}));
  }
  clouds.push_back(MakeScanCloud(test::ScanAt(0.0, Eigen::Vector3d::Zero(), 5e-5), {}));
  const RegistrationResult r =
      RegisterScans(clouds, {0.0, std::nan(""), std::nan("")}, RegistrationOptions{});
  EXPECT_EQ(r.scans[1].placement, ScanPlacement::kGlobal);
  EXPECT_EQ(r.scans[2].placement, ScanPlacement::kUnregistered);
  for (const PairResidual& p : r.pairs) EXPECT_NE(p.source, 2) << "in the pairs";
  std::vector<StanfordConfScan> conf;
  ASSERT_TRUE(ReadStanfordConf(dir + "/bun.conf", conf).ok());
  std::map<std::string, Pose3> lab;
  for (const auto& c : conf) lab[c.file] = c.world_from_scan;
  ExpectNear(r.world_from_scan[1], lab.at("bun000.ply").inverse() * lab.at("bun045.ply"), 0.3,
             1.0, "bun045 onto bun000, no angle");
}

// With the check of tagged angles off, and no waiting for far tagged scans, a tag 180 degrees off
// is trusted and placed against scan 0 alone; the scan without an angle between them then has
// two confident global results that the final poses cannot both meet, and the registration
// stops naming the scans instead of returning a wrong model.
TEST(RegistrationTest, FinalPosesThatContradictAConfidentResultAreAnError) {
  const Eigen::Vector3d centre(0.01, 0.0, -0.005);
  std::vector<ScanCloud> clouds;
  for (double a : {0.0, 40.0, 20.0})
    clouds.push_back(MakeScanCloud(test::ScanAt(a, centre, 5e-5, unsigned(a) + 1), {}));
  RegistrationOptions o;
  o.check_priors = false;
  o.max_prior_gap_deg = 180.0;
  o.try_axis_flip = false;
  std::string what;
  try {
    RegisterScans(clouds, {0.0, 220.0, std::nan("")}, o);
  } catch (const Error& e) {
    what = e.what();
  }
  std::printf("check off: %s\n", what.c_str());
  EXPECT_NE(what.find("ambiguous"), std::string::npos) << what;
  EXPECT_NE(what.find("scans 2 and 1"), std::string::npos) << what;
  // With the check on, the wrong tag is caught and the same scans register.
  const RegistrationResult r =
      RegisterScans(clouds, {0.0, 220.0, std::nan("")}, RegistrationOptions{});
  EXPECT_TRUE(r.scans[1].prior_rejected);
  ExpectNear(r.world_from_scan[1], test::WorldFromScan(40.0, centre), 0.1, 0.2,
             "40 deg scan tagged 220");
  ExpectNear(r.world_from_scan[2], test::WorldFromScan(20.0, centre), 0.1, 0.2,
             "20 deg scan without an angle");
}

TEST(RegistrationTest, StanfordConfErrorsNameTheLine) {
  const std::string path = std::string(ER_BIN_DIR) + "/bad_reconstruct_test.conf";
  std::filesystem::create_directories(ER_BIN_DIR);
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_TRUE(f);
    std::fputs("camera 0 0 0 0 0 0 1\nbmesh a.ply 0 0 0 0 0 0 1\nbmesh b.ply 1 2 3 0 0\n", f);
    std::fclose(f);
  }
  std::vector<StanfordConfScan> conf;
  const Status s = ReadStanfordConf(path, conf);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(":3:"), std::string::npos) << s.message();
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace er
