// etex import: Stanford range PLYs, plain PLY / OBJ point clouds and meshes as datasets that
// etex info accepts and reconstruct reads, and every bad-file case with a message naming the
// file and where in it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"
#include "common/dataset.h"
#include "host/import/obj_reader.h"
#include "host/import/scan_import.h"
#include "host/info/info.h"
#include "host/reconstruct/dataset_scans.h"
#include "tests/reconstruct/sim_scans.h"
#include "tests/reconstruct/synthetic_scan.h"

namespace er {
namespace {

namespace fs = std::filesystem;

// A range scan in Stanford's ASCII layout (as bun000.ply): no intensity, rows in file order.
std::string StanfordText(const RangeScan& s) {
  std::ostringstream v, g;
  int n = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (!s.valid[i]) {
      g << "0\n";
      continue;
    }
    v << s.points[i].x() << " " << s.points[i].y() << " " << s.points[i].z() << "\n";
    g << "1 " << n++ << "\n";
  }
  std::ostringstream out;
  out << "ply\nformat ascii 1.0\nobj_info num_cols " << s.cols << "\nobj_info num_rows " << s.rows
      << "\nelement vertex " << n
      << "\nproperty float x\nproperty float y\nproperty float z\nelement range_grid "
      << s.rows * s.cols << "\nproperty list uchar int vertex_indices\nend_header\n"
      << v.str() << g.str();
  return out.str();
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The error message of running f, "" when it does not throw.
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class ImportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Eigen::Vector3d centre(0.01, 0.0, -0.005);
    for (double a : {0.0, 40.0}) {
      const std::string path = dir() + "/scan" + std::to_string(int(a)) + ".ply";
      Write(path, StanfordText(test::ScanAt(a, centre, 0.0, 3)));
      stanford.push_back(path);
    }
  }
  std::string dir() const { return tmp.path(); }
  ScanImportOptions Options(std::vector<std::string> files,
                            std::vector<std::optional<double>> angles = {}) {
    ScanImportOptions o;
    o.files = std::move(files);
    o.angles_deg = std::move(angles);
    o.out = dir() + "/out";
    return o;
  }
  bool Wrote() const { return fs::exists(dir() + "/out/capture.json"); }

  test::TempDir tmp;
  std::vector<std::string> stanford;
};

TEST_F(ImportTest, StanfordRangeMakesADatasetInfoAcceptsAndReconstructReads) {
  ScanImportOptions o = Options(stanford, {0.0, 40.0});
  o.axis = Eigen::Vector3d(0, -2, 0);
  ImportStanfordRange(o);
  Dataset d;
  ASSERT_TRUE(OpenDataset(o.out, d).ok());
  EXPECT_TRUE(d.problems.empty()) << d.problems.front();
  const InfoReport info = BuildInfo(d);
  EXPECT_EQ(info.ExitCode(), 0) << (info.problems.empty() ? "" : info.problems.front());
  ASSERT_EQ(d.Frames(Pass::kRange).size(), 2u);
  EXPECT_DOUBLE_EQ(d.Frames(Pass::kRange)[1]->measured_angle_deg, 40.0);
  EXPECT_EQ(d.capture["import"]["format"], "stanford-range");

  // The stored grid is the file's grid.
  RangeScan orig, stored;
  ASSERT_TRUE(ReadRangeScanPly(stanford[1], orig).ok());
  ASSERT_TRUE(ReadRangeScanPly(d.PathOf(*d.Frames(Pass::kRange)[1]), stored).ok());
  ASSERT_EQ(stored.rows, orig.rows);
  ASSERT_EQ(stored.cols, orig.cols);
  EXPECT_EQ(stored.valid, orig.valid);
  for (std::size_t i = 0; i < orig.points.size(); ++i) {
    if (orig.valid[i]) {
      ASSERT_TRUE(stored.points[i].isApprox(orig.points[i]));
    }
  }

  ReconstructOptions ro;
  const DatasetScans in = LoadDatasetScans(d, ro);
  EXPECT_EQ(in.axis_source, "import");
  EXPECT_TRUE(ro.registration.axis.isApprox(Eigen::Vector3d(0, -1, 0)));
  EXPECT_FALSE(ro.scan.perspective);
  EXPECT_FALSE(in.world_from_first.has_value());
  ASSERT_EQ(in.clouds.size(), 2u);
  EXPECT_GT(in.clouds[0].points.size(), 1000u);
}

TEST_F(ImportTest, RealBunnyScansImport) {
  const std::string bunny = std::string(ER_SHARED_DATA_DIR) + "/bunny";
  if (!fs::exists(bunny + "/bun000.ply")) GTEST_SKIP() << "no bunny data";
  ImportStanfordRange(Options({bunny + "/bun000.ply", bunny + "/bun045.ply"}, {0, 45}));
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir() + "/out", d).ok());
  EXPECT_TRUE(d.problems.empty());
  EXPECT_EQ(d.Frames(Pass::kRange)[0]->width * d.Frames(Pass::kRange)[0]->height > 0, true);
  EXPECT_FALSE(d.capture["import"].contains("axis_scan"));
  ReconstructOptions ro;
  EXPECT_EQ(LoadDatasetScans(d, ro).axis_source, "estimated");
}

TEST_F(ImportTest, PlyPointCloudAndObjMeshImport) {
  // A point cloud on a sphere (no normals: reconstruct estimates them, outward).
  std::ostringstream ply;
  const int n = 400;
  ply << "ply\nformat ascii 1.0\nelement vertex " << n
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (int i = 0; i < n; ++i) {
    const double z = -1 + 2.0 * (i + 0.5) / n, phi = i * 2.399963, r = std::sqrt(1 - z * z);
    ply << 0.05 * r * std::cos(phi) << " " << 0.05 * r * std::sin(phi) << " " << 0.05 * z << "\n";
  }
  Write(dir() + "/cloud.ply", ply.str());
  ImportPointClouds(Options({dir() + "/cloud.ply"}), "ply");
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir() + "/out", d).ok());
  EXPECT_TRUE(d.problems.empty());
  EXPECT_EQ(d.Frames(Pass::kRange)[0]->pixel_format, "PLY-MESH");
  ReconstructOptions ro;
  ro.scan.outlier_neighbours = 0;
  const DatasetScans in = LoadDatasetScans(d, ro);
  EXPECT_EQ(in.axis_source, "estimated");
  EXPECT_TRUE(std::isnan(in.angles_deg[0]));  // no angle given: registered globally
  ASSERT_EQ(in.clouds[0].points.size(), std::size_t(n));
  int outward = 0;
  for (std::size_t i = 0; i < in.clouds[0].points.size(); ++i)
    outward += in.clouds[0].normals[i].dot(in.clouds[0].points[i]) > 0;
  EXPECT_GE(outward, n * 0.98);

  // A cube of quads with negative (relative) indices.
  fs::remove_all(dir() + "/out");
  Write(dir() + "/cube.obj",
        "# cube\no cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\n"
        "v 0 1 1\nvt 0 0\nf -8 -5 -6 -7\nf 5 6 7 8\nf 1/1 2/1 6/1 5/1\nf 2//1 3//1 7//1 6//1\n"
        "f 3 4 8 7\nf 4 1 5 8\n");
  TriMesh cube;
  ASSERT_TRUE(ReadObj(dir() + "/cube.obj", cube).ok());
  EXPECT_EQ(cube.vertices.size(), 8u);
  EXPECT_EQ(cube.faces.size(), 12u);
  EXPECT_EQ(cube.faces[0], Eigen::Vector3i(0, 3, 2));
  ImportPointClouds(Options({dir() + "/cube.obj", dir() + "/cube.obj"}, {0, 90}), "obj");
  ASSERT_TRUE(OpenDataset(dir() + "/out", d).ok());
  EXPECT_TRUE(d.problems.empty());
  EXPECT_EQ(d.Frames(Pass::kRange).size(), 2u);
  EXPECT_DOUBLE_EQ(d.Frames(Pass::kRange)[1]->commanded_angle_deg, 90.0);
  TriMesh stored;
  ASSERT_TRUE(ReadMeshPly(d.PathOf(*d.Frames(Pass::kRange)[0]), stored).ok());
  EXPECT_EQ(stored.faces.size(), 12u);
}

TEST_F(ImportTest, TruncatedPlyNamesTheFile) {
  const std::string text = StanfordText(test::ScanAt(0.0, Eigen::Vector3d::Zero()));
  Write(dir() + "/cut.ply", text.substr(0, text.size() * 2 / 3));
  const std::string e = ErrorOf([&] { ImportStanfordRange(Options({dir() + "/cut.ply"}, {0})); });
  std::printf("truncated ASCII: %s\n", e.c_str());
  EXPECT_NE(e.find("cut.ply"), std::string::npos) << e;
  EXPECT_TRUE(e.find("line") != std::string::npos || e.find("element") != std::string::npos) << e;
  // Binary, cut inside the range_grid.
  const std::vector<std::uint8_t> bytes = RangeScanPlyBytes(test::ScanAt(0.0, Eigen::Vector3d::Zero()));
  Write(dir() + "/cutbin.ply", std::string(bytes.begin(), bytes.begin() + bytes.size() - 100));
  const std::string eb = ErrorOf([&] { ImportStanfordRange(Options({dir() + "/cutbin.ply"}, {0})); });
  std::printf("truncated binary: %s\n", eb.c_str());
  EXPECT_NE(eb.find("cutbin.ply"), std::string::npos) << eb;
  EXPECT_NE(eb.find("element"), std::string::npos) << eb;
  EXPECT_FALSE(Wrote());
}

TEST_F(ImportTest, BadHeaderNamesTheLine) {
  Write(dir() + "/bad.ply",
        "ply\nformat ascii 1.0\nobj_info num_cols 2\nobj_info num_rows 1\nelement vertex many\n"
        "property float x\nend_header\n");
  const std::string e = ErrorOf([&] { ImportStanfordRange(Options({dir() + "/bad.ply"}, {0})); });
  std::printf("bad header: %s\n", e.c_str());
  EXPECT_NE(e.find("bad.ply"), std::string::npos) << e;
  EXPECT_NE(e.find("line 5"), std::string::npos) << e;
  Write(dir() + "/bad2.ply", "plyx\nformat ascii 1.0\nend_header\n");
  const std::string e2 = ErrorOf([&] { ImportPointClouds(Options({dir() + "/bad2.ply"}), "ply"); });
  std::printf("bad magic: %s\n", e2.c_str());
  EXPECT_NE(e2.find("bad2.ply"), std::string::npos) << e2;
  EXPECT_FALSE(Wrote());
}

TEST_F(ImportTest, WrongCountIsAnError) {
  // num_rows * num_cols = 6 grid cells declared, the range_grid has 4.
  Write(dir() + "/count.ply",
        "ply\nformat ascii 1.0\nobj_info num_cols 3\nobj_info num_rows 2\nelement vertex 2\n"
        "property float x\nproperty float y\nproperty float z\nelement range_grid 4\n"
        "property list uchar int vertex_indices\nend_header\n0 0 1\n0.001 0 1\n1 0\n1 1\n0\n0\n");
  const std::string e = ErrorOf([&] { ImportStanfordRange(Options({dir() + "/count.ply"}, {0})); });
  std::printf("wrong count: %s\n", e.c_str());
  EXPECT_NE(e.find("count.ply"), std::string::npos) << e;
  // An OBJ face naming a vertex that is not there.
  Write(dir() + "/count.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
  const std::string eo = ErrorOf([&] { ImportPointClouds(Options({dir() + "/count.obj"}), "obj"); });
  std::printf("wrong OBJ index: %s\n", eo.c_str());
  EXPECT_NE(eo.find("count.obj: line 4"), std::string::npos) << eo;
  EXPECT_FALSE(Wrote());
}

TEST_F(ImportTest, NonNumericObjLineNamesTheLine) {
  Write(dir() + "/bad.obj", "# x\nv 0 0 0\nv 1.0 abc 0\nv 0 1 0\nf 1 2 3\n");
  const std::string e = ErrorOf([&] { ImportPointClouds(Options({dir() + "/bad.obj"}), "obj"); });
  std::printf("non-numeric OBJ: %s\n", e.c_str());
  EXPECT_NE(e.find("bad.obj: line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("abc"), std::string::npos) << e;
  EXPECT_FALSE(Wrote());
}

// Files without an angle (none given, or "?") are marked unknown in the import record; the tag
// holds 0 and reconstruct reads NaN, the others keep theirs.
TEST_F(ImportTest, FilesWithoutAnAngleAreMarkedUnknown) {
  const std::vector<std::optional<double>> parsed = ParseAngleList("0,?,45", "--angles");
  ASSERT_EQ(parsed.size(), 3u);
  EXPECT_EQ(parsed[0], 0.0);
  EXPECT_FALSE(parsed[1].has_value());
  EXPECT_EQ(parsed[2], 45.0);
  EXPECT_NE(ErrorOf([] { ParseAngleList("0,??", "--angles"); }).find("\"??\""),
            std::string::npos);

  ImportStanfordRange(Options(stanford, {std::nullopt, 40.0}));
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir() + "/out", d).ok());
  EXPECT_TRUE(d.problems.empty());
  EXPECT_FALSE(d.capture["import"]["files"][0]["angle_known"].get<bool>());
  EXPECT_TRUE(d.capture["import"]["files"][1]["angle_known"].get<bool>());
  ReconstructOptions ro;
  const DatasetScans in = LoadDatasetScans(d, ro);
  ASSERT_EQ(in.angles_deg.size(), 2u);
  EXPECT_TRUE(std::isnan(in.angles_deg[0]));
  EXPECT_DOUBLE_EQ(in.angles_deg[1], 40.0);

  fs::remove_all(dir() + "/out");
  ImportStanfordRange(Options(stanford));  // no --angles at all
  ASSERT_TRUE(OpenDataset(dir() + "/out", d).ok());
  const DatasetScans none = LoadDatasetScans(d, ro);
  EXPECT_TRUE(std::isnan(none.angles_deg[0]) && std::isnan(none.angles_deg[1]));
}

TEST_F(ImportTest, AngleCountMismatchAndMissingFile) {
  const std::string e = ErrorOf([&] { ImportStanfordRange(Options(stanford, {0, 40, 80})); });
  EXPECT_NE(e.find("3 angles for 2 files"), std::string::npos) << e;
  const std::string e3 = ErrorOf([&] {
    ImportStanfordRange(Options({stanford[0], dir() + "/nope.ply"}, {0, 40}));
  });
  EXPECT_NE(e3.find("nope.ply: no such file"), std::string::npos) << e3;
  EXPECT_NE(ErrorOf([] { ParseNumberList("0,4x5", "--angles"); }).find("\"4x5\""),
            std::string::npos);
  EXPECT_FALSE(Wrote());
  // An existing capture is never overwritten.
  ImportStanfordRange(Options(stanford, {0, 40}));
  EXPECT_NE(ErrorOf([&] { ImportStanfordRange(Options(stanford, {0, 40})); }).find("already"),
            std::string::npos);
}

}  // namespace
}  // namespace er
