// Mesh simplification for the appearance model (host/cells/mesh_simplify.h, etex simplify): the
// triangle count lands at the target, the coarse surface stays close to the fine one (a sphere,
// where the distance to the true surface is known in closed form), closedness is kept, and bad
// input is refused with a clear message.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <sys/wait.h>

#include <Eigen/Geometry>

#include "host/cells/mesh_simplify.h"

namespace er {
namespace {

// Icosahedron subdivided `levels` times, vertices pushed onto the sphere of radius r.
TriMesh IcoSphere(int levels, float r) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  TriMesh m;
  for (auto v : std::initializer_list<Eigen::Vector3f>{{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                                        {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                                        {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}})
    m.vertices.push_back(v.normalized() * r);
  m.faces = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      if (auto it = mid.find(key); it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized() * r);
      return mid[key] = static_cast<int>(m.vertices.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& f : m.faces) {
      const int a = midpoint(f(0), f(1)), b = midpoint(f(1), f(2)), c = midpoint(f(2), f(0));
      next.insert(next.end(), {{f(0), a, c}, {f(1), b, a}, {f(2), c, b}, {a, b, c}});
    }
    m.faces = std::move(next);
  }
  return m;
}

// Largest distance to the sphere of radius r over the vertices, the face centroids and the edge
// midpoints (where a flat triangle strays furthest from a convex surface).
double MaxSphereDistance(const TriMesh& m, float r) {
  double worst = 0.0;
  auto at = [&](const Eigen::Vector3f& p) { worst = std::max(worst, std::abs(double(p.norm()) - r)); };
  for (const auto& f : m.faces) {
    const Eigen::Vector3f a = m.vertices[f(0)], b = m.vertices[f(1)], c = m.vertices[f(2)];
    for (const auto& p : {a, b, c, Eigen::Vector3f((a + b + c) / 3), Eigen::Vector3f((a + b) / 2),
                          Eigen::Vector3f((b + c) / 2), Eigen::Vector3f((c + a) / 2)})
      at(p);
  }
  return worst;
}

double Volume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& f : m.faces)
    v += m.vertices[f(0)].cast<double>().dot(m.vertices[f(1)].cast<double>().cross(m.vertices[f(2)].cast<double>())) / 6.0;
  return v;
}

// Every undirected edge on exactly two faces.
bool Closed(const TriMesh& m) {
  std::map<std::pair<int, int>, int> uses;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(f(k), f((k + 1) % 3))];
  for (const auto& [e, n] : uses)
    if (n != 2) return false;
  return !uses.empty();
}

TEST(Simplify, ReachesTheTargetAndStaysOnTheSurface) {
  const float r = 0.05f;
  const TriMesh fine = IcoSphere(4, r);  // 5120 triangles
  ASSERT_EQ(fine.faces.size(), 5120u);
  const double fine_dev = MaxSphereDistance(fine, r);
  for (int target : {1200, 300}) {
    SimplifyOptions o;
    o.triangles = target;
    SimplifyReport rep;
    const TriMesh coarse = SimplifyMesh(fine, o, &rep);
    SCOPED_TRACE("target " + std::to_string(target));
    EXPECT_LE(coarse.faces.size(), static_cast<std::size_t>(target));
    EXPECT_GE(coarse.faces.size(), static_cast<std::size_t>(0.95 * target));
    EXPECT_EQ(rep.out_triangles, coarse.faces.size());
    EXPECT_TRUE(rep.in_manifold);
    EXPECT_TRUE(rep.out_manifold);
    EXPECT_TRUE(Closed(coarse));
    EXPECT_EQ(coarse.normals.size(), coarse.vertices.size());
    // An ideal (equilateral, uniform) mesh of N triangles on the sphere has edge e with
    // N * sqrt(3)/4 e^2 = 4 pi r^2 and a centroid sag of (e^2 / 3) / (2 r); its volume falls
    // short by about 3 * (mean sag = half the centroid's) / r. Quadric collapse is not uniform:
    // allow three times the ideal, on top of the fine mesh's own sag (it is the reference).
    const double e2 = 4.0 * (4.0 * M_PI * r * r / target) / std::sqrt(3.0);
    const double sag = e2 / (6.0 * r);
    const double dev = MaxSphereDistance(coarse, r);
    EXPECT_LT(dev, fine_dev + 3.0 * sag) << "max distance " << dev << ", ideal sag " << sag;
    EXPECT_NEAR(Volume(coarse) / Volume(fine), 1.0, 3.0 * 1.5 * sag / r);
    // Orientation kept: outward normals (positive volume) like the input.
    EXPECT_GT(Volume(coarse), 0.0);
  }
}

TEST(Simplify, TargetAboveTheCountKeepsTheMesh) {
  const TriMesh fine = IcoSphere(2, 1.0f);
  SimplifyOptions o;
  o.triangles = 10000;
  const TriMesh same = SimplifyMesh(fine, o);
  EXPECT_EQ(same.faces.size(), fine.faces.size());
}

TEST(Simplify, RefusesBadInput) {
  SimplifyOptions o;
  o.triangles = 3;
  EXPECT_FALSE(o.Check().ok());
  EXPECT_THROW(SimplifyMesh(IcoSphere(1, 1.0f), o), Error);
  o.triangles = 100;
  TriMesh cloud;  // points only
  cloud.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(SimplifyMesh(cloud, o), Error);
  TriMesh bad = IcoSphere(1, 1.0f);
  bad.faces[0](1) = 999;  // index out of range
  EXPECT_THROW(SimplifyMesh(bad, o), Error);
}

int RunSimplifyCli(const std::string& args, std::string* err) {
  const std::string log = (std::filesystem::temp_directory_path() / "simplify_test_err.txt").string();
  const int rc = std::system((std::string(ER_BIN_DIR) + "/etex simplify " + args + " 2>" + log + " >/dev/null").c_str());
  std::FILE* f = std::fopen(log.c_str(), "r");
  err->clear();
  if (f) {
    std::array<char, 512> buf{};
    while (std::fgets(buf.data(), buf.size(), f)) *err += buf.data();
    std::fclose(f);
  }
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(Simplify, CommandWritesTheMeshAndRefusesBadArguments) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "er_simplify_test";
  std::filesystem::create_directories(dir);
  const std::string in = (dir / "sphere.ply").string(), out = (dir / "coarse.ply").string();
  ASSERT_TRUE(WriteMeshPly(in, IcoSphere(3, 0.05f)).ok());
  std::string err;
  ASSERT_EQ(RunSimplifyCli(in + " --triangles 400 --out " + out, &err), 0) << err;
  TriMesh got;
  ASSERT_TRUE(ReadMeshPly(out, got).ok());
  EXPECT_LE(got.faces.size(), 400u);
  EXPECT_GE(got.faces.size(), 380u);
  EXPECT_EQ(RunSimplifyCli(in + " --triangles 3 --out " + out, &err), 2);
  EXPECT_NE(err.find(">= 4"), std::string::npos) << err;
  EXPECT_EQ(RunSimplifyCli((dir / "missing.ply").string() + " --triangles 100 --out " + out, &err), 2);
  EXPECT_NE(err.find("missing.ply"), std::string::npos) << err;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace er
