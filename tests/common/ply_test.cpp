// PLY meshes and range scans: round trips, the formats other tools write, Stanford's real
// files, and every kind of broken file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/atomic_file.h"
#include "common/mesh.h"
#include "common/range_scan.h"

namespace er {
namespace {

namespace fs = std::filesystem;

class PlyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("er_ply_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Write(const std::string& name, const std::string& bytes) const {
    const std::string p = Path(name);
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::string Write(const std::string& name, const std::vector<std::uint8_t>& bytes) const {
    return Write(name, std::string(bytes.begin(), bytes.end()));
  }

  fs::path dir_;
};

std::string SharedData() { return ER_SHARED_DATA_DIR; }

// A small closed mesh (a tetrahedron) plus one loose vertex, every attribute filled with
// distinct values.
TriMesh FullMesh() {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.25f, -3.5f, 1e-3f}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.ComputeNormals();
  m.normals[4] = Eigen::Vector3f(0, 0, 1);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const float f = static_cast<float>(i);
    m.reflectance.push_back(0.1f + 0.17f * f);
    m.colours.emplace_back(0.05f * f, 1.0f - 0.2f * f, 0.5f);
    m.uvs.emplace_back(0.125f * f, 1.0f - 0.3f * f);
  }
  return m;
}

TEST_F(PlyTest, MeshRoundTripEveryAttributeCombination) {
  const TriMesh full = FullMesh();
  for (int mask = 0; mask < 32; ++mask) {
    SCOPED_TRACE("mask " + std::to_string(mask));
    TriMesh m;
    m.vertices = full.vertices;
    if (mask & 1) m.normals = full.normals;
    if (mask & 2) m.reflectance = full.reflectance;
    if (mask & 4) m.colours = full.colours;
    if (mask & 8) m.uvs = full.uvs;
    if (mask & 16) m.faces = full.faces;
    const std::string path = Path(std::to_string(mask) + "_mesh.ply");
    ASSERT_TRUE(WriteMeshPly(path, m).ok());
    std::string on_disk;
    ASSERT_TRUE(ReadFile(path, on_disk).ok());
    const std::vector<std::uint8_t> bytes = MeshPlyBytes(m);
    EXPECT_EQ(on_disk, std::string(bytes.begin(), bytes.end()));
    EXPECT_NE(on_disk.find("format binary_little_endian 1.0"), std::string::npos);

    TriMesh r;
    const Status s = ReadMeshPly(path, r);
    ASSERT_TRUE(s.ok()) << s.ToString();
    ASSERT_EQ(r.vertices.size(), m.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i) EXPECT_EQ(r.vertices[i], m.vertices[i]);
    ASSERT_EQ(r.normals.size(), m.normals.size());
    for (std::size_t i = 0; i < m.normals.size(); ++i) EXPECT_EQ(r.normals[i], m.normals[i]);
    EXPECT_EQ(r.reflectance, m.reflectance);
    ASSERT_EQ(r.colours.size(), m.colours.size());
    for (std::size_t i = 0; i < m.colours.size(); ++i) {
      // uchar quantisation: within half a step.
      EXPECT_LE((r.colours[i] - m.colours[i]).cwiseAbs().maxCoeff(), 0.5f / 255 + 1e-6f);
    }
    ASSERT_EQ(r.uvs.size(), m.uvs.size());
    for (std::size_t i = 0; i < m.uvs.size(); ++i) EXPECT_EQ(r.uvs[i], m.uvs[i]);
    ASSERT_EQ(r.faces.size(), m.faces.size());
    for (std::size_t i = 0; i < m.faces.size(); ++i) EXPECT_EQ(r.faces[i], m.faces[i]);
  }
}

TEST_F(PlyTest, ComputeNormalsIsAreaWeighted) {
  // Vertex 0 is a right-angle corner of both faces, so angle or uniform weighting would give
  // (0,1,1)/sqrt2; area weighting (areas 2 and 0.5) gives (0, 0.5, 2) normalised.
  TriMesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}, {1, 0, 0}, {5, 5, 5}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  m.ComputeNormals();
  ASSERT_EQ(m.normals.size(), 6u);
  const Eigen::Vector3f expected = Eigen::Vector3f(0, 0.5f, 2).normalized();
  EXPECT_LT((m.normals[0] - expected).norm(), 1e-6f);
  EXPECT_LT((m.normals[1] - Eigen::Vector3f(0, 0, 1)).norm(), 1e-6f);
  EXPECT_LT((m.normals[3] - Eigen::Vector3f(0, 1, 0)).norm(), 1e-6f);
  EXPECT_EQ(m.normals[5], Eigen::Vector3f::Zero());  // on no face

  // A closed counter-clockwise tetrahedron: every vertex normal points away from the centroid.
  TriMesh t = FullMesh();
  t.ComputeNormals();
  const Eigen::Vector3f centroid(0.25f, 0.25f, 0.25f);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(t.normals[i].norm(), 1.0f, 1e-6f);
    EXPECT_GT(t.normals[i].dot(t.vertices[i] - centroid), 0.0f) << "vertex " << i;
  }
}

TEST_F(PlyTest, ValidateNamesMeshAndProblem) {
  EXPECT_TRUE(FullMesh().Validate("full").ok());
  struct Case {
    const char* what;
    void (*spoil)(TriMesh&);
    const char* needle;
  };
  const Case cases[] = {
      {"index high", [](TriMesh& m) { m.faces[2][1] = 5; }, "face 2"},
      {"index negative", [](TriMesh& m) { m.faces[0][0] = -1; }, "face 0"},
      {"normals size", [](TriMesh& m) { m.normals.pop_back(); }, "normals"},
      {"reflectance size", [](TriMesh& m) { m.reflectance.push_back(0); }, "reflectance"},
      {"colours size", [](TriMesh& m) { m.colours.resize(2); }, "colours"},
      {"uvs size", [](TriMesh& m) { m.uvs.resize(1); }, "uvs"},
      {"nan vertex", [](TriMesh& m) { m.vertices[3].y() = std::nanf(""); }, "vertices[3]"},
      {"inf reflectance", [](TriMesh& m) { m.reflectance[1] = INFINITY; }, "reflectance[1]"},
      {"nan uv", [](TriMesh& m) { m.uvs[4].x() = std::nanf(""); }, "uvs[4]"},
  };
  for (const Case& c : cases) {
    TriMesh m = FullMesh();
    c.spoil(m);
    const Status s = m.Validate("my_mesh");
    EXPECT_FALSE(s.ok()) << c.what;
    EXPECT_NE(s.message().find("my_mesh"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(c.needle), std::string::npos) << c.what << ": " << s.message();
  }
  // An invalid mesh is refused, not written.
  TriMesh bad = FullMesh();
  bad.faces[0][0] = 99;
  const std::string p = Path("bad.ply");
  EXPECT_FALSE(WriteMeshPly(p, bad).ok());
  EXPECT_FALSE(fs::exists(p));
}

TEST_F(PlyTest, ReadsAsciiWithOtherToolsNames) {
  // Names and types other writers use: intensity, confidence (ignored), float colours, u v,
  // an unknown vertex property, uint list counts with vertex_index, a quad, an unknown element
  // with a list in the middle, CRLF line ends, comments.
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n"
      "element vertex 4\r\n"
      "property float x\r\nproperty float y\r\nproperty float z\r\n"
      "property float confidence\r\nproperty float intensity\r\n"
      "property float red\r\nproperty float green\r\nproperty float blue\r\n"
      "property double u\r\nproperty double v\r\nproperty int flags\r\n"
      "element material 2\r\nproperty list uchar float weights\r\nproperty uchar id\r\n"
      "element face 2\r\nproperty uchar tag\r\nproperty list uint int vertex_index\r\n"
      "end_header\r\n"
      "0 0 0 0.9 0.25 1 0 0 0.0 0.5 7\r\n"
      "1 0 0 0.8 0.5 0 1 0 1.0 0.5 7\r\n"
      "1 1 0 0.7 0.75 0 0 1 1.0 1.0 7\r\n"
      "0 1 -2.5e-1 0.6 1 0.5 0.5 0.5 0.0 1.0 7\r\n"
      "3 0.5 0.25 1e3 9\r\n"
      "0 42\r\n"
      "5 4 0 1 2 3\r\n"
      "6 3 0 2 1\r\n";
  TriMesh m;
  const Status s = ReadMeshPly(Write("a.ply", text), m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.vertices[3], Eigen::Vector3f(0, 1, -0.25f));
  EXPECT_EQ(m.reflectance, (std::vector<float>{0.25f, 0.5f, 0.75f, 1.0f}));
  ASSERT_EQ(m.colours.size(), 4u);
  EXPECT_EQ(m.colours[1], Eigen::Vector3f(0, 1, 0));
  EXPECT_EQ(m.colours[3], Eigen::Vector3f(0.5f, 0.5f, 0.5f));
  ASSERT_EQ(m.uvs.size(), 4u);
  EXPECT_EQ(m.uvs[2], Eigen::Vector2f(1, 1));
  EXPECT_TRUE(m.normals.empty());
  ASSERT_EQ(m.faces.size(), 3u);  // the quad as a fan, then the triangle
  EXPECT_EQ(m.faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m.faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m.faces[2], Eigen::Vector3i(0, 2, 1));
}

// Little-endian or big-endian bytes of a value.
template <typename T>
void Put(std::string& out, T v, bool big = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

std::string BinaryWithExtras(bool big) {
  std::string h = std::string("ply\nformat ") +
                  (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\n"
                  "element vertex 3\n"
                  "property double x\nproperty float y\nproperty list uchar short junk\n"
                  "property float z\nproperty ushort red\nproperty ushort green\n"
                  "property ushort blue\nproperty float texture_u\nproperty float texture_v\n"
                  "element edge 2\nproperty int a\nproperty int b\n"
                  "element face 1\nproperty list int uint vertex_indices\nproperty double area\n"
                  "end_header\n";
  for (int i = 0; i < 3; ++i) {
    Put<double>(h, 1.5 * i, big);
    Put<float>(h, -2.0f * i, big);
    Put<std::uint8_t>(h, static_cast<std::uint8_t>(i));  // junk list of i shorts
    for (int k = 0; k < i; ++k) Put<std::int16_t>(h, static_cast<std::int16_t>(-7), big);
    Put<float>(h, 0.5f + i, big);
    Put<std::uint16_t>(h, 65535, big);
    Put<std::uint16_t>(h, 0, big);
    Put<std::uint16_t>(h, static_cast<std::uint16_t>(i == 1 ? 65535 : 0), big);
    Put<float>(h, 0.25f * i, big);
    Put<float>(h, 1.0f - 0.25f * i, big);
  }
  for (int i = 0; i < 4; ++i) Put<std::int32_t>(h, 1000 + i, big);
  Put<std::int32_t>(h, 3, big);
  Put<std::uint32_t>(h, 2, big);
  Put<std::uint32_t>(h, 0, big);
  Put<std::uint32_t>(h, 1, big);
  Put<double>(h, 0.125, big);
  return h;
}

TEST_F(PlyTest, ReadsBinaryWithUnknownPropertiesAndElementsBothEndians) {
  for (bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    TriMesh m;
    const Status s = ReadMeshPly(Write("b.ply", BinaryWithExtras(big)), m);
    ASSERT_TRUE(s.ok()) << s.ToString();
    ASSERT_EQ(m.vertices.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(m.vertices[i], Eigen::Vector3f(1.5f * i, -2.0f * i, 0.5f + i));
      EXPECT_EQ(m.uvs[i], Eigen::Vector2f(0.25f * i, 1.0f - 0.25f * i));
    }
    EXPECT_EQ(m.colours[1], Eigen::Vector3f(1, 0, 1));
    EXPECT_EQ(m.colours[2], Eigen::Vector3f(1, 0, 0));
    ASSERT_EQ(m.faces.size(), 1u);
    EXPECT_EQ(m.faces[0], Eigen::Vector3i(2, 0, 1));
  }
}

RangeScan ScanWithHoles() {
  RangeScan scan;
  scan.Resize(5, 7);
  for (int r = 0; r < scan.rows; ++r) {
    for (int c = 0; c < scan.cols; ++c) {
      if ((r * 3 + c) % 4 == 0 || r == 2) continue;  // scattered holes and a missing row
      const std::size_t i = scan.Index(r, c);
      scan.points[i] = Eigen::Vector3f(0.01f * c, -0.02f * r, 0.5f + 0.001f * (r + c));
      scan.reflectance[i] = 0.03f * static_cast<float>(i) / 1.05f;
      scan.valid[i] = 1;
    }
  }
  return scan;
}

TEST_F(PlyTest, RangeScanRoundTripWithHoles) {
  RangeScan empty;
  empty.Resize(2, 3);
  RangeScan full;
  full.Resize(2, 2);
  for (std::size_t i = 0; i < 4; ++i) {
    full.points[i] = Eigen::Vector3f(1, 2, static_cast<float>(i));
    full.reflectance[i] = 1.0f;
    full.valid[i] = 1;
  }
  for (const RangeScan& scan : {ScanWithHoles(), empty, full}) {
    ASSERT_EQ(scan.points.size(), static_cast<std::size_t>(scan.rows * scan.cols));
    const std::vector<std::uint8_t> bytes = RangeScanPlyBytes(scan);
    RangeScan r;
    const Status s = ParseRangeScanPly(bytes, "mem", r);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(r.rows, scan.rows);
    EXPECT_EQ(r.cols, scan.cols);
    EXPECT_EQ(r.valid, scan.valid);
    EXPECT_EQ(r.ValidCount(), scan.ValidCount());
    for (std::size_t i = 0; i < scan.valid.size(); ++i) {
      if (!scan.valid[i]) {
        EXPECT_EQ(r.reflectance[i], 0.0f);
        continue;
      }
      EXPECT_EQ(r.points[i], scan.points[i]) << i;
      EXPECT_EQ(r.reflectance[i], scan.reflectance[i]) << i;
    }
    // And through a file, as the dataset stores it.
    const std::string path = Path("scan.ply");
    ASSERT_TRUE(WriteFileAtomic(path, bytes).ok());
    RangeScan f;
    ASSERT_TRUE(ReadRangeScanPly(path, f).ok());
    EXPECT_EQ(f.valid, scan.valid);
  }
  const RangeScan holes = ScanWithHoles();
  EXPECT_EQ(holes.ValidCount(), 21u);  // 35 cells, 7 in row 2, 7 more on the (3r+c)%4 pattern
  EXPECT_EQ(holes.Index(3, 4), 25u);
}

// A Stanford-style ASCII range image written by hand.
std::string AsciiScan(const std::string& grid_lines, int vertices = 2,
                      const std::string& info = "obj_info num_cols 2\nobj_info num_rows 2\n") {
  std::string t = "ply\nformat ascii 1.0\nobj_info is_cyberware_data 1\n" + info +
                  "element vertex " + std::to_string(vertices) +
                  "\nproperty float x\nproperty float y\nproperty float z\n"
                  "element range_grid 4\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < vertices; ++i) t += std::to_string(i) + " 0.5 -1\n";
  return t + grid_lines;
}

TEST_F(PlyTest, RangeScanAsciiWithoutIntensity) {
  RangeScan r;
  const std::string text = AsciiScan("0\n1 1\n0\n1 0\n");
  const Status s = ParseRangeScanPly(
      {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, "hand", r);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(r.rows, 2);
  EXPECT_EQ(r.cols, 2);
  EXPECT_EQ(r.valid, (std::vector<std::uint8_t>{0, 1, 0, 1}));
  EXPECT_EQ(r.points[r.Index(0, 1)], Eigen::Vector3f(1, 0.5f, -1));
  EXPECT_EQ(r.points[r.Index(1, 1)], Eigen::Vector3f(0, 0.5f, -1));
  EXPECT_EQ(r.reflectance, (std::vector<float>{0, 0, 0, 0}));
}

TEST_F(PlyTest, RangeScanBadGridsAreErrors) {
  struct Case {
    const char* what;
    std::string text;
    const char* needle;
  };
  const Case cases[] = {
      {"index out of range", AsciiScan("0\n1 2\n0\n0\n"), "out of range"},
      {"two indices", AsciiScan("0\n2 0 1\n0\n0\n"), "0 or 1"},
      {"grid size mismatch",
       AsciiScan("0\n0\n0\n0\n", 2, "obj_info num_cols 3\nobj_info num_rows 2\n"), "rows"},
      {"no num_rows", AsciiScan("0\n0\n0\n0\n", 2, "obj_info num_cols 2\n"), "num_rows"},
      {"bad num_cols", AsciiScan("0\n0\n0\n0\n", 2, "obj_info num_cols two\nobj_info num_rows 2\n"),
       "num_cols"},
      {"truncated grid", AsciiScan("0\n1 1\n0\n"), "line 18 (element range_grid item 3"},
  };
  for (const Case& c : cases) {
    RangeScan r;
    const Status s = ReadRangeScanPly(Write("g.ply", c.text), r);
    EXPECT_FALSE(s.ok()) << c.what;
    EXPECT_NE(s.message().find(Path("g.ply")), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(c.needle), std::string::npos) << c.what << ": " << s.message();
  }
  RangeScan r;
  std::vector<std::uint8_t> bytes = RangeScanPlyBytes(ScanWithHoles());
  bytes.resize(bytes.size() - 3);  // cut into the last grid cell's index
  const Status s = ParseRangeScanPly(bytes, "cut.ply", r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("cut.ply: element range_grid item 34"), std::string::npos)
      << s.message();
}

TEST_F(PlyTest, BadMeshFilesAreErrorsNamingFileAndPlace) {
  const std::vector<std::uint8_t> good = MeshPlyBytes(FullMesh());
  const std::string good_text(good.begin(), good.end());
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  // The last 4 bytes are the last face's third index: make it the vertex count (one too high).
  std::string bad_index = good_text;
  const std::int32_t five = 5;
  std::memcpy(&bad_index[bad_index.size() - 4], &five, 4);

  struct Case {
    const char* what;
    std::string bytes;
    const char* needle;
    Code code;
  };
  const Case cases[] = {
      {"truncated binary", good_text.substr(0, good_text.size() - 6), "element face item 3",
       Code::kDataLoss},
      {"truncated binary vertices", good_text.substr(0, good_text.find("end_header") + 11 + 40),
       "more than the", Code::kDataLoss},
      {"truncated ascii", ascii.substr(0, ascii.size() - 3), "line 13 (element face item 0",
       Code::kDataLoss},
      {"truncated ascii far", ascii.substr(0, ascii.size() - 12), "line 3: element vertex declares",
       Code::kDataLoss},
      {"bad magic", "plx\n" + ascii.substr(4), "bad magic", Code::kDataLoss},
      {"empty file", "", "bad magic", Code::kDataLoss},
      {"unsupported format", replace(ascii, "ascii", "xml"), "line 2: unsupported format",
       Code::kUnsupported},
      {"binary index out of range", bad_index, "element face item 3", Code::kDataLoss},
      {"ascii index out of range", replace(ascii, "3 0 1 2", "3 0 1 3"), "line 13",
       Code::kDataLoss},
      {"negative index", replace(ascii, "3 0 1 2", "3 0 -1 2"), "out of range", Code::kDataLoss},
      {"absurd count", replace(ascii, "vertex 3", "vertex 4000000000"),
       "line 3: element vertex declares", Code::kDataLoss},
      {"absurd face count", replace(good_text, "face 4", "face 99999999999"),
       "element face declares", Code::kDataLoss},
      {"bad count", replace(ascii, "vertex 3", "vertex -3"), "bad count", Code::kDataLoss},
      {"non-numeric token", replace(ascii, "1 0 0\n", "1 zero 0\n"), "line 11", Code::kDataLoss},
      {"uchar out of range", replace(ascii, "3 0 1 2", "300 0 1 2"), "line 13", Code::kDataLoss},
      {"no end_header", ascii.substr(0, ascii.find("end_header")), "end_header", Code::kDataLoss},
      {"unknown keyword", replace(ascii, "element face", "elephant face"), "line 7",
       Code::kDataLoss},
      {"no vertex element", replace(ascii, "element vertex", "element point"), "no vertex element",
       Code::kDataLoss},
      {"two-index face", replace(ascii, "3 0 1 2", "2 0 1 5"), "face has 2 vertices",
       Code::kDataLoss},
      {"nan vertex", replace(ascii, "1 0 0\n", "1 nan 0\n"), "vertices[1]", Code::kDataLoss},
  };
  for (const Case& c : cases) {
    TriMesh m;
    m.vertices = {{9, 9, 9}};
    const std::string path = Write("bad.ply", c.bytes);
    const Status s = ReadMeshPly(path, m);
    EXPECT_FALSE(s.ok()) << c.what;
    EXPECT_EQ(s.code(), c.code) << c.what << ": " << s.ToString();
    EXPECT_NE(s.message().find(path), std::string::npos) << c.what << ": " << s.message();
    EXPECT_NE(s.message().find(c.needle), std::string::npos) << c.what << ": " << s.message();
    EXPECT_EQ(m.vertices.size(), 1u) << c.what << ": output touched on failure";
  }
  TriMesh m;
  const Status missing = ReadMeshPly(Path("nope.ply"), m);
  EXPECT_EQ(missing.code(), Code::kNotFound);
  EXPECT_NE(missing.message().find(Path("nope.ply")), std::string::npos);
  // The unchanged files do read (so the cases above fail for the reason named).
  EXPECT_TRUE(ReadMeshPly(Write("good.ply", good_text), m).ok());
  EXPECT_TRUE(ReadMeshPly(Write("good_ascii.ply", ascii), m).ok());
}

// The text lines of a file, CR stripped.
std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    lines.push_back(l);
  }
  return lines;
}

TEST_F(PlyTest, StanfordBunnyRangeImage) {
  const std::string path = SharedData() + "/bunny/bun000.ply";
  if (!fs::exists(path)) GTEST_SKIP() << "no shared data at " << SharedData();
  const auto t0 = std::chrono::steady_clock::now();
  RangeScan scan;
  const Status s = ReadRangeScanPly(path, scan);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(s.ok()) << s.ToString();
  RecordProperty("read_ms", std::to_string(ms));
  EXPECT_EQ(scan.cols, 512);
  EXPECT_EQ(scan.rows, 400);
  ASSERT_EQ(scan.valid.size(), 512u * 400u);

  // Ground truth from the file itself, read the slow, obvious way.
  const std::vector<std::string> lines = Lines(path);
  std::size_t end = 0;
  while (end < lines.size() && lines[end] != "end_header") ++end;
  ASSERT_LT(end, lines.size());
  const std::size_t nv = 40256;
  ASSERT_GE(lines.size(), end + 1 + nv + 512 * 400);
  std::size_t one_index = 0;
  std::size_t first_cell = SIZE_MAX;
  for (std::size_t i = 0; i < 512 * 400; ++i) {
    const std::string& l = lines[end + 1 + nv + i];
    if (l.rfind("1 ", 0) == 0) {
      ++one_index;
      if (first_cell == SIZE_MAX) first_cell = i;
    }
  }
  EXPECT_EQ(one_index, nv);
  EXPECT_EQ(scan.ValidCount(), one_index);
  std::istringstream first(lines[end + 1]);
  float x, y, z;
  first >> x >> y >> z;
  ASSERT_NE(first_cell, SIZE_MAX);
  EXPECT_TRUE(scan.valid[first_cell]);
  EXPECT_EQ(scan.points[first_cell], Eigen::Vector3f(x, y, z));

  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < scan.valid.size(); ++i) {
    if (scan.valid[i]) centroid += scan.points[i].cast<double>();
  }
  centroid /= static_cast<double>(scan.ValidCount());
  // The documented row order: row 0 is the bottom (smallest y).
  double low_rows = 0, high_rows = 0;
  std::size_t n_low = 0, n_high = 0;
  for (int r = 0; r < scan.rows; ++r) {
    for (int c = 0; c < scan.cols; ++c) {
      const std::size_t i = scan.Index(r, c);
      if (!scan.valid[i]) {
        EXPECT_EQ(scan.reflectance[i], 0.0f);
        continue;
      }
      EXPECT_TRUE(scan.points[i].allFinite());
      // The bunny is about 0.15 m across: every point within 0.1 m of the centroid on each axis.
      EXPECT_LT((scan.points[i].cast<double>() - centroid).cwiseAbs().maxCoeff(), 0.1)
          << r << "," << c;
      EXPECT_EQ(scan.reflectance[i], 0.0f);  // Stanford's files have no intensity
      (r < 200 ? low_rows : high_rows) += scan.points[i].y();
      (r < 200 ? n_low : n_high) += 1;
    }
  }
  ASSERT_GT(n_low, 0u);
  ASSERT_GT(n_high, 0u);
  EXPECT_LT(low_rows / n_low + 0.02, high_rows / n_high);
}

TEST_F(PlyTest, StanfordBunnyTruncatedNamesLine) {
  const std::string path = SharedData() + "/bunny/bun000.ply";
  if (!fs::exists(path)) GTEST_SKIP() << "no shared data at " << SharedData();
  std::string data;
  ASSERT_TRUE(ReadFile(path, data).ok());
  const std::vector<std::string> lines = Lines(path);
  std::size_t header_lines = 0;
  while (header_lines < lines.size() && lines[header_lines] != "end_header") ++header_lines;
  ++header_lines;
  auto line_start = [&](std::size_t line) {  // 1-based line number -> byte offset
    std::size_t at = 0;
    for (std::size_t i = 1; i < line; ++i) at = data.find('\n', at) + 1;
    return at;
  };
  // Cut just after the first character of a grid line near the end: the body reader runs
  // out there and names that line.
  const std::size_t line = header_lines + 40256 + 512 * 400 - 5;
  RangeScan scan;
  Status s = ReadRangeScanPly(Write("bun_cut.ply", data.substr(0, line_start(line) + 1)), scan);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(Path("bun_cut.ply") + ": line " + std::to_string(line) + " "),
            std::string::npos)
      << s.message();
  // Cut in the middle of the vertices: the header's size check names the vertex element.
  s = ReadRangeScanPly(Write("bun_cut2.ply", data.substr(0, line_start(header_lines + 1000) + 8)),
                       scan);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(Path("bun_cut2.ply") + ": line " + std::to_string(header_lines - 6) +
                             ": element vertex declares 40256 items"),
            std::string::npos)
      << s.message();
}

TEST_F(PlyTest, StanfordBunnyZipperMesh) {
  const std::string path = SharedData() + "/bunny/bun_zipper_res2.ply";
  if (!fs::exists(path)) GTEST_SKIP() << "no shared data at " << SharedData();
  TriMesh m;
  const Status s = ReadMeshPly(path, m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.vertices.size(), 8171u);
  EXPECT_EQ(m.faces.size(), 16301u);
  EXPECT_TRUE(m.normals.empty());
  ASSERT_EQ(m.reflectance.size(), 8171u);  // from "intensity"; "confidence" is ignored
  const std::vector<std::string> lines = Lines(path);
  std::size_t end = 0;
  while (end < lines.size() && lines[end] != "end_header") ++end;
  ASSERT_LT(end + 1 + 8171, lines.size());
  std::istringstream first(lines[end + 1]);
  float x, y, z, confidence, intensity;
  first >> x >> y >> z >> confidence >> intensity;
  EXPECT_EQ(m.vertices[0], Eigen::Vector3f(x, y, z));
  EXPECT_EQ(m.reflectance[0], intensity);
  std::istringstream face(lines[end + 1 + 8171]);
  int n, a, b, c;
  face >> n >> a >> b >> c;
  EXPECT_EQ(m.faces[0], Eigen::Vector3i(a, b, c));
  EXPECT_TRUE(m.Validate("zipper").ok());

  // A range image read as a mesh is a point cloud: the grid element is skipped.
  TriMesh cloud;
  ASSERT_TRUE(ReadMeshPly(SharedData() + "/bunny/bun000.ply", cloud).ok());
  EXPECT_EQ(cloud.vertices.size(), 40256u);
  EXPECT_TRUE(cloud.faces.empty());
}

}  // namespace
}  // namespace er
