#pragma once
// How much of each pixel the mesh covers in one frame, as the camera integrates it: 1 inside the
// object, 0 on the background, and at the silhouette (a pixel whose 3 x 3 neighbourhood holds
// both hits and misses of the pixel-centre rays) the fraction of n x n sub-pixel rays that hit.
// The warp uses it to un-mix silhouette pixels from the black background (image_sample.h):
// sampled as they are, they darken the cells of grazing triangles, and synthesis then mixes the
// darkened texture with black a second time.
#include <vector>

#include "common/raycast/ray_caster.h"
#include "host/cells/cell_frames.h"

namespace er {

// W x H coverage fractions, row-major; `subsamples` rays per axis at silhouette pixels.
std::vector<float> CoverageMask(const RayCaster& caster, const CellFrame& frame, int subsamples, int threads);

}  // namespace er
