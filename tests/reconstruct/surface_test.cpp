// The surface stage on synthetic turntable scans with a known object, and the hole filler.
#include <gtest/gtest.h>

#include <cstdio>

#include "host/reconstruct/mesh_distance.h"
#include "host/reconstruct/mesh_holes.h"
#include "host/reconstruct/surface.h"
#include "tests/reconstruct/synthetic_scan.h"

namespace er {
namespace {

TEST(SurfaceTest, ClosedMeshOnTheTrueSurfaceWithReflectance) {
  const Eigen::Vector3d centre(0.005, 0.0, 0.0);
  std::vector<ScanCloud> clouds;
  std::vector<Pose3> poses;
  std::vector<Eigen::Vector3f> truth_pts;  // seen points of the true surface, world frame
  for (int k = 0; k < 8; ++k) {
    const double a = 45.0 * k;
    const RangeScan scan = test::ScanAt(a, centre);
    clouds.push_back(MakeScanCloud(scan, ScanCloudOptions{}));
    poses.push_back(test::WorldFromScan(a, centre));  // true poses: this tests the surface only
    for (const auto& p : clouds.back().points) truth_pts.push_back((poses.back() * p).cast<float>());
  }
  SurfaceOptions o;
  o.triangles = 4000;
  o.voxel = 0.001;  // keeps the test quick; the synthetic scans are 1 mm grids
  SurfaceReport rep;
  const TriMesh m = BuildSurface(clouds, poses, o, &rep);
  const DistanceStats d = Summarise(PointToSurfaceDistances(m, truth_pts));
  std::printf("synthetic surface: %zu triangles, seen surface to mesh mean %.3f mm, p95 %.3f mm; "
              "edge-manifold %d vertex-manifold %d watertight %d, %zu loops capped, %.1f s\n",
              m.faces.size(), d.mean * 1e3, d.p95 * 1e3, rep.edge_manifold, rep.vertex_manifold,
              rep.watertight, rep.hole_loops, rep.seconds);
  EXPECT_LT(d.mean, 0.0003);
  EXPECT_LT(d.p95, 0.001);
  EXPECT_TRUE(rep.edge_manifold);
  EXPECT_TRUE(rep.vertex_manifold);
  EXPECT_TRUE(rep.watertight);
  EXPECT_NEAR(double(m.faces.size()), o.triangles, 0.02 * o.triangles);
  ASSERT_EQ(m.reflectance.size(), m.vertices.size());
  ASSERT_EQ(m.normals.size(), m.vertices.size());
  // Reflectance follows the paint (0.7 where x > 0, 0.3 elsewhere) away from the border.
  int checked = 0, right = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (std::abs(m.vertices[v].x()) < 0.003) continue;
    ++checked;
    right += std::abs(m.reflectance[v] - (m.vertices[v].x() > 0 ? 0.7f : 0.3f)) < 0.05f;
  }
  std::printf("reflectance right on %d of %d vertices\n", right, checked);
  EXPECT_GT(right, 0.98 * checked);
  EXPECT_TRUE(m.Validate("synthetic mesh").ok());
}

TriMesh Octahedron() {
  TriMesh m;
  m.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return m;
}

TEST(SurfaceTest, HoleFillerClosesLoopsWithTheSurfacesOrientation) {
  TriMesh m = Octahedron();
  ASSERT_EQ(CountEdges(m).boundary, 0u);
  // Open the top: remove the four faces around vertex 4, leaving a 4-edge loop.
  m.faces.erase(m.faces.begin(), m.faces.begin() + 4);
  ASSERT_EQ(CountEdges(m).boundary, 4u);
  const HoleFillReport r = FillHolesWithFans(m);
  EXPECT_TRUE(r.closed);
  EXPECT_EQ(r.loops, 1u);
  EXPECT_EQ(CountEdges(m).boundary, 0u);
  const ManifoldCheck mc = CheckManifold(m, true);
  EXPECT_TRUE(mc.watertight);
  // Orientation: outward everywhere means a positive signed volume and unique directed edges.
  double vol = 0;
  for (const auto& f : m.faces)
    vol += m.vertices[f(0)].dot(m.vertices[f(1)].cross(m.vertices[f(2)])) / 6.0f;
  EXPECT_GT(vol, 0.0);
  m.ComputeNormals();
  EXPECT_TRUE(m.Validate("capped").ok());
}

}  // namespace
}  // namespace er
