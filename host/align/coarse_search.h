#pragma once
// A global search before the gradient ascent. EMMA's basin is about 15 px wide on the default
// capture (measured: beyond that the Parzen MI has spurious maxima), so the start is first
// brought into it by maximising a histogram mutual information on downsampled images: a grid
// over the dominant degrees of freedom (the object's translation across the image), then
// Nelder-Mead over all six from the best few grid cells, level by level.
// The model property here is silhouette-aware, as MeshLab's: every pixel of the downsampled
// image is a sample, u = 0 where the model does not project, else 1 + the quantised property of
// the nearest model point (reflectance and facing, or facing alone), v = image intensity. The
// model is splatted with a z-buffer, so no ray is cast and any pose can be scored.
#include <functional>
#include <vector>

#include "common/geometry.h"
#include "host/align/align_image.h"
#include "host/align/align_options.h"
#include "host/align/pose_param.h"
#include "host/align/surface_pool.h"

namespace er {

// One image at the search's resolutions, and the model points to splat.
class CoarseFrame {
 public:
  CoarseFrame(const SurfacePool& pool, const AlignImage& image, const Intrinsics& k, const AlignOptions& o);
  int levels() const { return static_cast<int>(levels_.size()); }
  // Histogram MI (nats) of the silhouette-aware property against the image at `level`.
  double Score(const Pose3& cam_from_world, int level) const;

 private:
  struct Level {
    int factor = 1, w = 0, h = 0;
    std::vector<float> v;  // intensity, box-downsampled
  };
  const SurfacePool& pool_;
  Intrinsics k_;
  bool use_reflectance_;
  std::vector<int> points_;  // pool indices splatted at every level
  std::vector<unsigned char> refl_bin_;  // per entry of points_: its reflectance quartile
  std::vector<Level> levels_;
  mutable std::vector<float> zbuf_;
  mutable std::vector<unsigned char> label_;
  mutable std::vector<double> hist_;
};

struct CoarseResult {
  Vec6 theta = Vec6::Zero();  // the best move found, in the caller's local parameterisation
  double score = 0;
  int evaluations = 0;
};

// Maximises score(theta, level) (theta in pixel units, see pose_param.h): a grid over theta[3],
// theta[4] at the coarsest level, then Nelder-Mead from the best o.coarse_starts cells at each
// level, keeping the best half of the starts per level (bad starts stop early).
CoarseResult CoarseSearch(const std::function<double(const Vec6&, int)>& score, int levels, const AlignOptions& o);

}  // namespace er
