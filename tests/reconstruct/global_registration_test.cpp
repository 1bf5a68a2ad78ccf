// Global pair registration (no prior) on synthetic scans with a known pose and on the real bunny
// scans against the lab's bun.conf.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "host/reconstruct/global_registration.h"
#include "host/reconstruct/omp_limit.h"
#include "host/reconstruct/register_scans.h"
#include "host/reconstruct/stanford_conf.h"
#include "tests/reconstruct/synthetic_scan.h"

namespace er {
namespace {

const std::string kBunny = std::string(ER_SHARED_DATA_DIR) + "/bunny";
const std::vector<std::string> kFiles = {"bun000.ply", "bun045.ply", "bun090.ply",
                                         "bun180.ply", "bun270.ply", "bun315.ply"};

TEST(GlobalRegistrationTest, SyntheticPairFromNoPrior) {
  const Eigen::Vector3d centre(0.012, 0.0, -0.008);
  std::vector<ScanCloud> clouds;
  for (double a : {0.0, 50.0})
    clouds.push_back(MakeScanCloud(test::ScanAt(a, centre, 5e-5, unsigned(a) + 1),
                                   ScanCloudOptions{}));
  const OmpThreadLimit one(1);
  const std::vector<GlobalPair> g = RegisterPairsGlobally(clouds, {{1, 0}}, {});
  ASSERT_EQ(g.size(), 1u);
  const Pose3 truth = test::WorldFromScan(50.0, centre);
  const double deg = RotationAngleDeg(truth.inverse() * g[0].target_from_source);
  const double mm = (g[0].target_from_source.translation() - truth.translation()).norm() * 1e3;
  std::printf("synthetic 50 deg pair: overlap %.2f, RMS %.3f mm, rotation error %.3f deg, "
              "translation error %.3f mm\n", g[0].overlap, g[0].rms * 1e3, deg, mm);
  EXPECT_TRUE(g[0].confident);
  EXPECT_LT(deg, 0.1);
  EXPECT_LT(mm, 0.2);
}

TEST(GlobalRegistrationTest, BunnyPairsAgainstTheLab) {
  if (!std::filesystem::exists(kBunny + "/bun.conf")) GTEST_SKIP() << "no bunny data";
  std::vector<ScanCloud> clouds;
  for (const auto& f : kFiles) {
    RangeScan s;
    ASSERT_TRUE(ReadRangeScanPly(kBunny + "/" + f, s).ok());
    clouds.push_back(MakeScanCloud(s, ScanCloudOptions{}));
  }
  std::vector<StanfordConfScan> conf;
  ASSERT_TRUE(ReadStanfordConf(kBunny + "/bun.conf", conf).ok());
  std::map<std::string, Pose3> lab;
  for (const auto& c : conf) lab[c.file] = c.world_from_scan;
  std::vector<std::pair<int, int>> pairs;
  for (int s = 1; s < 6; ++s)
    for (int t = 0; t < s; ++t) pairs.push_back({s, t});
  const OmpThreadLimit one(1);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<GlobalPair> g = RegisterPairsGlobally(clouds, pairs, {});
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%zu pairs in %.1f s\n", g.size(), sec);
  int confident = 0;
  for (const GlobalPair& p : g) {
    const Pose3 truth = lab.at(kFiles[p.target]).inverse() * lab.at(kFiles[p.source]);
    const double deg = RotationAngleDeg(truth.inverse() * p.target_from_source);
    const double mm =
        (p.target_from_source.translation() - truth.translation()).norm() * 1e3;
    std::printf("%s -> %s: overlap %.2f, RMS %.3f mm, %s; error %.2f deg, %.2f mm\n",
                kFiles[p.source].c_str(), kFiles[p.target].c_str(), p.overlap, p.rms * 1e3,
                p.confident ? "confident" : "not confident", deg, mm);
    // A confident result is a right one: this is what lets it overrule a tagged prior.
    if (p.confident) {
      ++confident;
      EXPECT_LT(deg, 1.0) << kFiles[p.source] << " -> " << kFiles[p.target];
      EXPECT_LT(mm, 2.0) << kFiles[p.source] << " -> " << kFiles[p.target];
    }
  }
  // Every scan's neighbours by angle (45 degrees apart) register confidently.
  EXPECT_GE(confident, 4);
}

}  // namespace
}  // namespace er
