// The etex export and etex import colmap commands: exit codes and what they leave.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/export/export_fixture.h"

namespace er {
namespace {

const std::string kEtex = std::string(ER_BIN_DIR) + "/etex";

TEST(ExportCli, ExportsAndImportsBack) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  std::string out;
  ASSERT_EQ(test::RunCommand(kEtex + " export " + d.dir + " --format colmap --out " + tmp.path() + "/c", out), 0) << out;
  EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/c/sparse/0/images.txt"));
  EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/c/images/000001.png"));
  ASSERT_EQ(test::RunCommand(kEtex + " import colmap " + tmp.path() + "/c --out " + tmp.path() + "/back", out), 0)
      << out;
  ASSERT_EQ(test::RunCommand(kEtex + " info " + tmp.path() + "/back", out), 0) << out;
  EXPECT_NE(out.find("colour 8/8"), std::string::npos) << out;
  ASSERT_EQ(test::RunCommand(kEtex + " export " + d.dir + " --format stl --out " + tmp.path() + "/s", out), 0) << out;
  EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/s/mesh.stl"));
}

TEST(ExportCli, Refusals) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  std::string out;
  EXPECT_EQ(test::RunCommand(kEtex + " export " + d.dir + " --format png --out " + tmp.path() + "/x", out), 2) << out;
  EXPECT_NE(out.find("colmap|nerf|gltf|stl|obj"), std::string::npos) << out;
  EXPECT_EQ(test::RunCommand(kEtex + " export " + d.dir + " --format gltf --model " + tmp.path() +
                                 "/none.etex --out " + tmp.path() + "/g", out), 1) << out;
  EXPECT_EQ(test::RunCommand(kEtex + " export " + tmp.path() + "/nowhere --format stl --out " + tmp.path() + "/s", out),
            1) << out;
  EXPECT_EQ(test::RunCommand(kEtex + " import colmap " + tmp.path() + " --out " + tmp.path() + "/back", out), 1) << out;
  EXPECT_NE(out.find("no COLMAP text model"), std::string::npos) << out;
}

}  // namespace
}  // namespace er
