// `etex import stanford-range` and `etex reconstruct` on the six real bunny scans as a new user
// runs them: without angles, and with the table axis given the wrong way round. The poses in
// reconstruct.json are held to the lab's bun.conf. Skips when the data or etex is absent.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

#include "common/json_reader.h"
#include "host/reconstruct/register_scans.h"
#include "host/reconstruct/stanford_conf.h"
#include "tests/reconstruct/sim_scans.h"

namespace er {
namespace {

const std::string kBunny = std::string(ER_SHARED_DATA_DIR) + "/bunny";
const std::vector<std::string> kFiles = {"bun000.ply", "bun045.ply", "bun090.ply",
                                         "bun180.ply", "bun270.ply", "bun315.ply"};

class BunnyCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kBunny + "/bun.conf")) GTEST_SKIP() << "no bunny data";
    if (!std::ifstream(etex_)) GTEST_SKIP() << "etex is not built: " << etex_;
  }
  // Imports the scans with `import_args`, reconstructs, returns reconstruct.json.
  nlohmann::json Run(const std::string& import_args) {
    const std::string dir = tmp_.path() + "/capture";
    std::string files;
    for (const auto& f : kFiles) files += " " + kBunny + "/" + f;
    const std::string log = " >> " + tmp_.path() + "/out.txt 2>&1";
    const std::string import = etex_ + " import --log-level warn stanford-range" + files +
                               import_args + " --out " + dir + log;
    EXPECT_EQ(std::system(import.c_str()), 0) << import;
    const std::string rec = etex_ + " reconstruct " + dir + " --log-level warn" + log;
    EXPECT_EQ(std::system(rec.c_str()), 0) << rec;
    nlohmann::json report;
    EXPECT_TRUE(ReadJsonFile(dir + "/etex/reconstruct.json", report).ok());
    return report;
  }
  // Every scan within 0.3 deg and 1 mm of bun.conf, both relative to bun000.
  void ExpectLabPoses(const nlohmann::json& report) {
    std::vector<StanfordConfScan> conf;
    ASSERT_TRUE(ReadStanfordConf(kBunny + "/bun.conf", conf).ok());
    std::map<std::string, Pose3> lab;
    for (const auto& c : conf) lab[c.file] = c.world_from_scan;
    ASSERT_EQ(report["scans"].size(), kFiles.size());
    std::vector<Pose3> ours(kFiles.size());
    for (std::size_t i = 0; i < kFiles.size(); ++i)
      ASSERT_TRUE(PoseFromJson(report["scans"][i]["world_from_scan"], ours[i], "pose").ok())
          << kFiles[i];
    for (std::size_t i = 0; i < kFiles.size(); ++i) {
      const Pose3 o = ours[0].inverse() * ours[i];
      const Pose3 t = lab.at(kFiles[0]).inverse() * lab.at(kFiles[i]);
      const double deg = RotationAngleDeg(t.inverse() * o);
      const double mm = (o.translation() - t.translation()).norm() * 1e3;
      const auto& reg = report["scans"][i]["registration"];
      std::printf("%s: %s, %.3f deg, %.3f mm from bun.conf; overlap %.2f, RMS %.3f mm\n",
                  kFiles[i].c_str(), reg["placement"].get<std::string>().c_str(), deg, mm,
                  reg["overlap"].get<double>(), reg["rms_point_to_plane_m"].get<double>() * 1e3);
      EXPECT_LT(deg, 0.3) << kFiles[i];
      EXPECT_LT(mm, 1.0) << kFiles[i];
    }
    EXPECT_TRUE(report["registration"]["unregistered"].empty());
    std::printf("pairs RMS %.3f mm, %d triangles, %.1f s\n",
                report["pairs_rms_m"].get<double>() * 1e3, report["mesh"]["triangles"].get<int>(),
                report["seconds"]["total"].get<double>());
    EXPECT_TRUE(report["mesh"]["watertight"].get<bool>());
    EXPECT_GT(report["mesh"]["triangles"].get<int>(), 9000);
  }

  const std::string etex_ = std::string(ER_BIN_DIR) + "/etex";
  test::TempDir tmp_;
};

TEST_F(BunnyCliTest, WithoutAnglesEveryScanIsPlacedGlobally) {
  const nlohmann::json report = Run("");
  ExpectLabPoses(report);
  EXPECT_EQ(report["scans"][0]["registration"]["placement"], "reference");
  for (std::size_t i = 1; i < kFiles.size(); ++i) {
    EXPECT_EQ(report["scans"][i]["registration"]["placement"], "global") << kFiles[i];
    EXPECT_TRUE(report["scans"][i]["table_angle_deg"].is_null()) << kFiles[i];
  }
}

TEST_F(BunnyCliTest, AxisGivenTheWrongWayRoundIsReversedAndReported) {
  const nlohmann::json report = Run(" --angles 0,45,90,180,270,315 --axis 0,1,0");
  ExpectLabPoses(report);
  EXPECT_TRUE(report["registration"]["axis_reversed"].get<bool>());
  for (std::size_t i = 1; i < kFiles.size(); ++i)
    EXPECT_EQ(report["scans"][i]["registration"]["placement"], "tagged_prior") << kFiles[i];
}

}  // namespace
}  // namespace er
