// Visibility and warping of single triangles in hand-made scenes with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "common/raycast/ray_caster.h"
#include "host/cells/cell_builder.h"
#include "host/cells/coverage_mask.h"
#include "host/cells/image_sample.h"
#include "host/cells/ycrcb.h"

namespace er {
namespace {

// Camera at the origin looking down +z (cam_from_world = identity), 160 x 120.
CellFrame FrontCamera() {
  CellFrame f;
  f.intrinsics = Intrinsics{160, 120, 150.0, 150.0, 80.0, 60.0};
  return f;
}

// Adds triangle (a, b, c) wound so that it faces the origin (or away from it).
void AddTri(TriMesh& m, Eigen::Vector3f a, Eigen::Vector3f b, Eigen::Vector3f c, bool facing = true) {
  const int n = static_cast<int>(m.vertices.size());
  const bool faces_origin = (b - a).cross(c - a).dot(-a) > 0;
  m.vertices.push_back(a);
  if (faces_origin == facing) {
    m.vertices.push_back(b), m.vertices.push_back(c);
  } else {
    m.vertices.push_back(c), m.vertices.push_back(b);
  }
  m.faces.emplace_back(n, n + 1, n + 2);
}

// A grid of small triangles on the plane z = 2 (about 9 px per edge).
TriMesh PlaneGrid(int cells = 20, float half = 1.2f) {
  TriMesh m;
  const float h = 2 * half / cells;
  for (int a = 0; a < cells; ++a)
    for (int b = 0; b < cells; ++b) {
      const float x = -half + a * h, y = -half + b * h;
      AddTri(m, {x, y, 2}, {x + h, y, 2}, {x, y + h, 2});
      AddTri(m, {x + h, y, 2}, {x + h, y + h, 2}, {x, y + h, 2});
    }
  return m;
}

// The known paint of the plane: linear in the 3D point.
void Paint(const Eigen::Vector3f& p, float rgb[3]) {
  rgb[0] = 110 + 40 * p.x();
  rgb[1] = 90 + 35 * p.y();
  rgb[2] = 130 - 25 * p.x() + 15 * p.y();
}

// The image a pinhole camera sees of the painted plane (exact per pixel centre, 8-bit).
RgbImage RenderPlane(const CellFrame& f) {
  RgbImage img;
  img.width = f.intrinsics.width, img.height = f.intrinsics.height;
  img.data.resize(static_cast<std::size_t>(img.width) * img.height * 3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const Vec3 d = f.intrinsics.Unproject(x + 0.5, y + 0.5);
      const Eigen::Vector3f p = (d * (2.0 / d.z())).cast<float>();
      float rgb[3];
      Paint(p, rgb);
      for (int k = 0; k < 3; ++k) img.At(x, y)[k] = static_cast<std::uint8_t>(std::lround(rgb[k]));
    }
  return img;
}

struct WarpError {
  double y_mean = 0, y_max = 0, c_mean = 0, c_max = 0;
  int texels = 0;
};

WarpError MeasureWarp(int S) {
  const TriMesh mesh = PlaneGrid();
  std::unique_ptr<RayCaster> caster;
  EXPECT_TRUE(RayCaster::Create(mesh, caster).ok());
  const CellFrame f = FrontCamera();
  const RgbImage img = RenderPlane(f);
  const CellLayout L{S, ChromaLayout::k411};
  const int N = L.texels(), B = L.blocks();
  WarpError e;
  int blocks = 0;
  std::vector<float> row;
  std::vector<std::uint8_t> known;
  for (int face = 0; face < static_cast<int>(mesh.faces.size()); ++face) {
    const int vis = WarpTriangle(mesh, *caster, face, L, f, img, row, known);
    // Only triangles well inside the image: their bilinear neighbours are all on the plane.
    const Eigen::Vector3f& v0 = mesh.vertices[mesh.faces[face][0]];
    if (std::abs(v0.x()) > 0.9f || std::abs(v0.y()) > 0.6f) continue;
    EXPECT_EQ(vis, N) << "face " << face;
    const Eigen::Vector3f e1 = mesh.vertices[mesh.faces[face][1]] - v0, e2 = mesh.vertices[mesh.faces[face][2]] - v0;
    std::vector<double> cr(B, 0), cb(B, 0), cnt(B, 0);
    for (int i = 0; i < S; ++i)
      for (int j = 0; j < S - i; ++j) {
        float rgb[3];
        Paint(v0 + L.TexelB1(i) * e1 + L.TexelB1(j) * e2, rgb);
        const YCrCb want = RgbToYCrCb(rgb[0], rgb[1], rgb[2]);
        const double d = std::abs(row[CellLayout::Index(i, j, S)] - want.y);
        e.y_mean += d, e.y_max = std::max(e.y_max, d), ++e.texels;
        const int b = L.BlockOf(i, j);
        cr[b] += want.cr, cb[b] += want.cb, cnt[b] += 1;
      }
    for (int b = 0; b < B; ++b) {
      const double d = std::max(std::abs(row[N + b] - cr[b] / cnt[b]), std::abs(row[N + B + b] - cb[b] / cnt[b]));
      e.c_mean += d, e.c_max = std::max(e.c_max, d), ++blocks;
    }
  }
  e.y_mean /= std::max(1, e.texels);
  e.c_mean /= std::max(1, blocks);
  return e;
}

// Texels smaller than a pixel (S = 12 on ~9 px edges): bilinear sampling of an image that is a
// linear function of the (fronto-parallel) surface point is exact up to the image's 8-bit
// rounding (<= 0.5), and so is every block's chroma (a mean of exact values).
TEST(Warp, BilinearIsExactForLinearPaint) {
  const WarpError e = MeasureWarp(12);
  ASSERT_GT(e.texels, 1000);
  EXPECT_LT(e.y_max, 0.51);
  EXPECT_LT(e.y_mean, 0.3);
  EXPECT_LT(e.c_max, 0.51);
}

// Texels spanning ~4.5 px (S = 2): box averaging of 4 x 4 sub-samples. Symmetric sub-samples of
// a linear function average to its centre value, except where the footprint is clipped at the
// triangle's edges; the paint changes ~0.4 levels per pixel, so that stays within ~1 level.
TEST(Warp, BoxFilterForCoarseTexels) {
  const WarpError e = MeasureWarp(2);
  ASSERT_GT(e.texels, 100);
  EXPECT_LT(e.y_mean, 1.0);
  EXPECT_LT(e.y_max, 2.0);
}

TEST(Visibility, BackFacingAndOccludedTrianglesGetNoSamples) {
  TriMesh m;
  AddTri(m, {-0.5f, -0.7f, 2}, {0.5f, -0.7f, 2}, {-0.5f, 0.1f, 2});            // 0: visible
  AddTri(m, {0.6f, -0.3f, 2}, {1.0f, -0.3f, 2}, {0.6f, 0.1f, 2}, false);      // 1: faces away
  AddTri(m, {-0.9f, 0.6f, 3}, {-0.6f, 0.6f, 3}, {-0.9f, 0.9f, 3});            // 2: behind 3
  AddTri(m, {-0.4f, 0.1f, 1.2f}, {0.4f, 0.1f, 1.2f}, {-0.4f, 0.45f, 1.2f});   // 3: occluder
  AddTri(m, {-0.9f, -0.2f, 2.5f}, {-0.3f, -0.2f, 2.5f}, {-0.9f, 0.2f, 2.5f}); // 4: half behind 0
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(m, caster).ok());
  const CellFrame f = FrontCamera();
  RgbImage img;
  img.width = 160, img.height = 120;
  img.data.assign(160 * 120 * 3, 100);
  const CellLayout L{10, ChromaLayout::k411};
  std::vector<float> row;
  std::vector<std::uint8_t> known;
  EXPECT_EQ(WarpTriangle(m, *caster, 0, L, f, img, row, known), L.texels());
  EXPECT_EQ(WarpTriangle(m, *caster, 1, L, f, img, row, known), -1);
  EXPECT_EQ(WarpTriangle(m, *caster, 2, L, f, img, row, known), 0);
  EXPECT_EQ(WarpTriangle(m, *caster, 3, L, f, img, row, known), L.texels());
  const int partial = WarpTriangle(m, *caster, 4, L, f, img, row, known);
  EXPECT_GT(partial, 0);
  EXPECT_LT(partial, L.texels());
  // Texel by texel, against where the first hit along the texel's ray is.
  const Eigen::Vector3f v0 = m.vertices[12], e1 = m.vertices[13] - v0, e2 = m.vertices[14] - v0;
  for (int i = 0; i < L.S; ++i)
    for (int j = 0; j < L.S - i; ++j) {
      const Eigen::Vector3f P = v0 + L.TexelB1(i) * e1 + L.TexelB1(j) * e2;
      const RayHit h = caster->Intersect(Eigen::Vector3f::Zero(), P.normalized(), 0, 100);
      ASSERT_TRUE(h.hit);
      EXPECT_EQ(known[CellLayout::Index(i, j, L.S)] != 0, h.face == 4) << i << "," << j;
    }
  // A block is known when any of its texels is.
  const int N = L.texels();
  for (int b = 0; b < L.blocks(); ++b) {
    bool any = false;
    for (int i = 0; i < L.S; ++i)
      for (int j = 0; j < L.S - i; ++j)
        if (L.BlockOf(i, j) == b && known[CellLayout::Index(i, j, L.S)]) any = true;
    EXPECT_EQ(known[N + b] != 0, any);
  }
}

// One flat-coloured triangle over a black backdrop, imaged as the simulated camera does (2 x 2
// sub-pixel rays averaged in linear light). Sampled as they are, the outline's pixels darken the
// texels next to the edges; un-mixed with the coverage mask, every texel reads the paint.
TEST(Warp, SilhouettePixelsAreUnmixedFromTheBackdrop) {
  TriMesh mesh;
  AddTri(mesh, {-0.6f, -0.5f, 2}, {0.5f, -0.3f, 2}, {-0.2f, 0.55f, 2});
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(mesh, caster).ok());
  const CellFrame f = FrontCamera();
  const float paint[3] = {180, 120, 60};
  RgbImage img;
  img.width = f.intrinsics.width, img.height = f.intrinsics.height;
  img.data.assign(static_cast<std::size_t>(img.width) * img.height * 3, 0);
  double area = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      int hits = 0;
      for (int sy = 0; sy < 2; ++sy)
        for (int sx = 0; sx < 2; ++sx) {
          const Eigen::Vector3f d = f.intrinsics.Unproject(x + (sx + 0.5) / 2, y + (sy + 0.5) / 2).normalized().cast<float>();
          hits += caster->Intersect(Eigen::Vector3f::Zero(), d, 0, 1e9f).hit;
        }
      area += hits / 4.0;
      for (int k = 0; k < 3; ++k)
        img.At(x, y)[k] = static_cast<std::uint8_t>(std::lround(LinearToSrgbLevel(SrgbLevelToLinear(static_cast<int>(paint[k])) * hits / 4.0f)));
    }
  const std::vector<float> cover = CoverageMask(*caster, f, 2, 1);
  double cover_sum = 0;
  int partial = 0;
  for (float c : cover) cover_sum += c, partial += c > 0 && c < 1;
  EXPECT_NEAR(cover_sum, area, 1e-6 * area);  // the same rays as the image's
  EXPECT_GT(partial, 50);
  EXPECT_EQ(cover[0], 0.0f);

  const YCrCb truth = RgbToYCrCb(paint[0], paint[1], paint[2]);
  const CellLayout L{32, ChromaLayout::k411};
  std::vector<float> row;
  std::vector<std::uint8_t> known;
  double worst_plain = 0, worst_unmixed = 0;
  ASSERT_EQ(WarpTriangle(mesh, *caster, 0, L, f, img, row, known), L.texels());
  for (int i = 0; i < L.texels(); ++i) worst_plain = std::max<double>(worst_plain, std::abs(row[i] - truth.y));
  ASSERT_EQ(WarpTriangle(mesh, *caster, 0, L, f, img, row, known, &cover), L.texels());
  for (int i = 0; i < L.texels(); ++i) worst_unmixed = std::max<double>(worst_unmixed, std::abs(row[i] - truth.y));
  EXPECT_GT(worst_plain, 20.0);    // the edge texels pick up the black backdrop
  EXPECT_LT(worst_unmixed, 3.0);   // un-mixing leaves 8-bit rounding, amplified by 1 / coverage
  std::vector<float> wrong(7, 1.0f);
  EXPECT_THROW(WarpTriangle(mesh, *caster, 0, L, f, img, row, known, &wrong), Error);
}

}  // namespace
}  // namespace er
