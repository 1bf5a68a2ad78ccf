// The hull's own marching cubes against Open3D's UniformTSDFVolume (the extractor it replaces)
// on the same distances: same vertices, same triangles in the same order and winding.
#include <gtest/gtest.h>

#include <cmath>

#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/integration/UniformTSDFVolume.h>

#include "host/hull/marching_cubes.h"

namespace er {
namespace {

// Two overlapping balls and a separate small one, clamped like the carve's truncation.
CarveGrid Blobs(int n, double voxel) {
  CarveGrid g;
  g.n = n;
  g.voxel = voxel;
  g.origin = Vec3(-0.013, 0.02, 0.5);
  g.sdf.resize(static_cast<std::size_t>(n) * n * n);
  const double trunc = 3 * voxel, L = n * voxel;
  const Vec3 c1 = g.origin + Vec3(0.40, 0.45, 0.50) * L, c2 = g.origin + Vec3(0.60, 0.50, 0.45) * L;
  const Vec3 c3 = g.origin + Vec3(0.20, 0.80, 0.25) * L;
  for (int x = 0; x < n; ++x)
    for (int y = 0; y < n; ++y)
      for (int z = 0; z < n; ++z) {
        const Vec3 p = g.origin + (Vec3(x, y, z) + Vec3::Constant(0.5)) * voxel;
        const double d = std::min({(p - c1).norm() - 0.22 * L, (p - c2).norm() - 0.18 * L, (p - c3).norm() - 0.07 * L});
        g.sdf[(static_cast<std::size_t>(x) * n + y) * n + z] = static_cast<float>(std::clamp(d, -trunc, trunc));
      }
  return g;
}

TEST(MarchingCubesTest, MatchesOpen3dUniformTsdfVolume) {
  const CarveGrid g = Blobs(48, 0.002);
  const IsoSurface ours = MarchingCubes(g);
  float trunc = 0;
  for (float d : g.sdf) trunc = std::max(trunc, std::abs(d));
  open3d::pipelines::integration::UniformTSDFVolume vol(g.n * g.voxel, g.n, trunc,
                                                        open3d::pipelines::integration::TSDFVolumeColorType::NoColor,
                                                        g.origin);
  ASSERT_EQ(vol.voxels_.size(), g.sdf.size());
  for (std::size_t i = 0; i < g.sdf.size(); ++i) {
    vol.voxels_[i].tsdf_ = g.sdf[i] / trunc;
    vol.voxels_[i].weight_ = 1.0f;
  }
  const auto theirs = vol.ExtractTriangleMesh();
  ASSERT_GT(ours.triangles.size(), 1000u);
  ASSERT_EQ(ours.vertices.size(), theirs->vertices_.size());
  ASSERT_EQ(ours.triangles.size(), theirs->triangles_.size());
  double worst = 0;
  for (std::size_t i = 0; i < ours.vertices.size(); ++i)
    worst = std::max(worst, (ours.vertices[i] - theirs->vertices_[i]).norm());
  EXPECT_LT(worst, 1e-6 * g.voxel);  // theirs divides the distances by the truncation first
  for (std::size_t t = 0; t < ours.triangles.size(); ++t) ASSERT_EQ(ours.triangles[t], theirs->triangles_[t]) << t;
}

TEST(MarchingCubesTest, VerticesLieOnTheZeroLevelOfABall) {
  CarveGrid g;
  g.n = 40;
  g.voxel = 0.001;
  g.sdf.resize(40 * 40 * 40);
  const Vec3 c = Vec3::Constant(0.02);
  const double r = 0.012;
  for (int x = 0; x < 40; ++x)
    for (int y = 0; y < 40; ++y)
      for (int z = 0; z < 40; ++z)
        g.sdf[(x * 40 + y) * 40 + z] = static_cast<float>(((Vec3(x, y, z) + Vec3::Constant(0.5)) * 0.001 - c).norm() - r);
  const IsoSurface s = MarchingCubes(g);
  ASSERT_FALSE(s.vertices.empty());
  double worst = 0, volume = 0;
  for (const auto& v : s.vertices) worst = std::max(worst, std::abs((v - c).norm() - r));
  for (const auto& t : s.triangles)
    volume += s.vertices[t(0)].dot(s.vertices[t(1)].cross(s.vertices[t(2)])) / 6.0;
  EXPECT_LT(worst, 0.05 * g.voxel);  // linear interpolation of a distance that is nearly linear
  // Closed, and wound the way HullSurface expects (it flips a mesh of negative volume).
  EXPECT_NEAR(std::abs(volume), 4.0 / 3.0 * M_PI * r * r * r, 0.02 * 4.0 / 3.0 * M_PI * r * r * r);
}

TEST(MarchingCubesTest, RefusesAGridOfTheWrongSize) {
  CarveGrid g;
  g.n = 4;
  g.voxel = 0.01;
  g.sdf.assign(63, 1.0f);
  EXPECT_THROW(MarchingCubes(g), Error);
}

}  // namespace
}  // namespace er
