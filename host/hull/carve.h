#pragma once
// Voxel carving: the visual hull as a signed distance on a cubic grid, from the views'
// silhouettes. A point's value is the largest, over the carving views, of its projection's
// signed distance to that view's outline (scaled to metres at the point's depth): < 0 inside
// every silhouette, i.e. inside the hull. A view the point projects outside of says nothing.
#include <cstddef>
#include <vector>

#include "common/geometry.h"
#include "host/hull/hull_views.h"

namespace er {

struct AlignedBox {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  Vec3 Size() const { return hi - lo; }
};

struct CarveGrid {
  Vec3 origin = Vec3::Zero();  // corner of voxel (0, 0, 0); voxel centres at origin + (i + 0.5) * voxel
  double voxel = 0;            // edge length, metres
  int n = 0;                   // voxels per side (the grid is a cube)
  std::vector<float> sdf;      // n^3, metres, > 0 outside; index (x * n + y) * n + z
  std::size_t inside = 0;      // voxels with sdf < 0
};

// The box where every carving view's frustum overlaps (sampled on a coarse grid around the
// point nearest all optical axes). Throws when they do not overlap.
AlignedBox FrustumBox(const std::vector<HullView>& views);

// The box of a coarse, conservative carve inside `frustum` (`cells` along its longest side),
// padded by one coarse cell. Throws when nothing survives: poses and silhouettes disagree.
AlignedBox CoarseHullBox(const std::vector<HullView>& views, const AlignedBox& frustum, int cells);

// The fine carve: a cube of `voxels` per side around `box` (padded by `margin_voxels`), values
// clamped to +-`truncation_voxels` voxels; the outermost layer is outside so the surface closes.
CarveGrid CarveHull(const std::vector<HullView>& views, const AlignedBox& box, int voxels,
                    double margin_voxels, double truncation_voxels);

}  // namespace er
