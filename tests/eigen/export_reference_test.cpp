#include "host/eigen/cell_export.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "host/eigen/synthetic_cells.h"

namespace er {
namespace {

std::string TempDir(const std::string& tag) {
  const auto dir = std::filesystem::temp_directory_path() / ("etex_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

TEST(CellExport, NpyRoundTripAndHeader) {
  const std::string dir = TempDir("npy");
  const Eigen::MatrixXf X = MakeSyntheticCell({.poses = 7, .values = 11, .seed = 4});
  WriteNpy(dir + "/a.npy", X);
  EXPECT_TRUE(ReadNpy(dir + "/a.npy") == X);
  std::ifstream f(dir + "/a.npy", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), {});
  ASSERT_GE(bytes.size(), 10u);
  EXPECT_EQ(bytes.substr(1, 5), "NUMPY");
  const std::size_t hlen = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  EXPECT_EQ((10 + hlen) % 64, 0u);  // the spec's alignment of the data
  EXPECT_EQ(bytes.size(), 10 + hlen + 7 * 11 * 4);
  std::ofstream(dir + "/bad.npy") << "not numpy";
  EXPECT_THROW(ReadNpy(dir + "/bad.npy"), Error);
  std::filesystem::remove_all(dir);
}

std::vector<CellInput> Cells() {
  std::vector<CellInput> cells;
  for (int i = 0; i < 6; ++i) {
    CellInput c;
    c.cell_id = 7 + i;
    c.texels = 40;
    c.X = MakeSyntheticCell({.poses = i % 2 ? 90 : 40, .values = 60, .rank = 1 + i % 3, .highlights = i % 2,
                             .seed = 300u + i});
    for (int m = 0; m < c.X.rows(); ++m) c.poses.push_back(static_cast<std::uint32_t>(2 * m));
    cells.push_back(std::move(c));
  }
  return cells;
}

TEST(CellExport, ExportImportRoundTrip) {
  const std::string dir = TempDir("cells");
  const std::vector<CellInput> cells = Cells();
  ExportCells(dir, cells);
  const std::vector<CellInput> back = ImportCells(dir);
  ASSERT_EQ(back.size(), cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    EXPECT_EQ(back[i].cell_id, cells[i].cell_id);
    EXPECT_EQ(back[i].poses, cells[i].poses);
    EXPECT_EQ(back[i].texels, cells[i].texels);
    EXPECT_TRUE(back[i].X == cells[i].X);
  }
  std::filesystem::remove_all(dir);
}

// The NumPy reference and the C++ code choose the same k on the same files (both Gram routes:
// the cells alternate M < D and M > D). Skips where Debian's python3-numpy is absent.
TEST(CellExport, NumpyReferenceAgreesOnK) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with numpy not available";
  const std::string dir = TempDir("ref");
  const std::vector<CellInput> cells = Cells();
  ExportCells(dir, cells);
  for (const char* mean : {"per-texel", "scalar"}) {
    const std::string cmd = std::string("env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 ") +
                            ER_SOURCE_DIR + "/scripts/reference/eigen_reference.py " + dir +
                            " --eigenratio 0.99 --mean " + mean + " --out " + dir + "/ref.json";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream f(dir + "/ref.json");
    const nlohmann::json ref = nlohmann::json::parse(f);
    ASSERT_EQ(ref["cells"].size(), cells.size());
    CompressOptions o;
    o.eigen.eigenratio = 0.99;
    o.eigen.mean = ParseMeanMode(mean);
    const CompressResult r = CompressCells(cells, o);
    for (std::size_t i = 0; i < cells.size(); ++i) {
      EXPECT_EQ(ref["cells"][i]["id"].get<std::uint32_t>(), cells[i].cell_id);
      EXPECT_EQ(ref["cells"][i]["k"].get<int>(), r.cells[i].basis.k()) << mean << " cell " << i;
      EXPECT_NEAR(ref["cells"][i]["ratio"].get<double>(), r.cells[i].ratio, 1e-9);
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace er
