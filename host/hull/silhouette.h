#pragma once
// Object silhouettes from colour frames on a dark background: a brightness threshold cleaned by
// morphology (after the recipe the Middlebury authors give: threshold 0.19, dilate 10 px, erode 7 px;
// we dilate 8, see below), and the signed distance to the silhouette's outline that the carving samples.
#include <cstdint>
#include <vector>

#include "common/image_io.h"
#include "common/status.h"

namespace er {

struct SilhouetteOptions {
  double threshold = 0.19;  // object where the brightest channel exceeds this (0..1 of full scale)
  // The Middlebury authors dilate by 10: their +3 px net makes the hull's outline about 3 px too
  // wide for the alignment's silhouette term (dino, frame mode: 0 of 20 recoveries under 1 px
  // with 10, 19 of 20 with 8 at 256 voxels, docs/alignment.md); +1 px still closes the gaps.
  int dilate_px = 8;        // closing: dilate by a disc of this radius (pixels) ...
  int erode_px = 7;         // ... then erode by this one; dilate > erode grows it (conservative)
  int min_blob_px = 200;    // object blobs smaller than this (pixels) are noise and dropped

  Status Check() const;
};

// One byte per pixel, row-major: 1 = object, 0 = background.
struct Mask {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;
  std::uint8_t At(int x, int y) const { return data[static_cast<std::size_t>(y) * width + x]; }
  std::size_t Count() const;
};

Mask ExtractSilhouette(const RgbImage& img, const SilhouetteOptions& o);

// Signed distance in pixels from each pixel centre to the silhouette's outline: > 0 outside
// the object, < 0 inside (|d| >= 0.5 since the outline runs between pixels).
std::vector<float> SignedDistance(const Mask& m);

// Intersection over union of two masks of one size (1 when both are empty).
double MaskIoU(const Mask& a, const Mask& b);

}  // namespace er
