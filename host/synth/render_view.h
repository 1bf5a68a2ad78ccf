#pragma once
// Synthesis (the paper's Eq. 15, then "aligning each cell appearance to the 3D model"): per pixel
// a ray from the camera finds the triangle and barycentrics; the cell's row R = g V^T + mean
// gives Y at the texels (bilinear between texels) and Cr, Cb at the blocks (bilinear between
// block centres); YCrCb -> RGB. Where does g come from is the caller's: a captured pose's row of
// G (CapturedPoseCoefficients), or later an interpolated one.
#include <cstdint>
#include <vector>

#include "common/geometry.h"
#include "common/image_io.h"
#include "host/synth/synth_model.h"

namespace er {

// Per-pixel origin of a synthesised value.
enum PixelSource : std::uint8_t {
  kPixelBackground = 0,
  kPixelOwnRow = 1,     // the cell's coefficients for this very view
  kPixelApproxRow = 2,  // a stand-in (the cell has no row at this pose: nearest pose's row)
  kPixelNoCell = 3,     // the triangle has no cell (never seen): drawn black
};

struct SynthImage {
  RgbImage rgb;                       // background black
  std::vector<std::uint8_t> alpha;    // 255 where the mesh is hit, else 0
  std::vector<std::uint8_t> source;   // PixelSource per pixel
};

// Supplies a cell's k coefficients for the view being drawn.
class CoefficientSource {
 public:
  virtual ~CoefficientSource() = default;
  // Fills g (k values) for model cell `cell`; false when it has none. `approximate`: g is not
  // the view's own (for the metrics).
  virtual bool Row(const SynthModel& m, std::size_t cell, std::vector<float>& g, bool& approximate) const = 0;
};

// Captured pose p: the cell's row for p, or when the cell has none (not visible enough at p)
// the row of its pose nearest in table angle.
class CapturedPoseCoefficients final : public CoefficientSource {
 public:
  explicit CapturedPoseCoefficients(std::size_t pose) : pose_(pose) {}
  bool Row(const SynthModel& m, std::size_t cell, std::vector<float>& g, bool& approximate) const override;

 private:
  std::size_t pose_;
};

struct RenderOptions {
  // Silhouette pixels (hit and miss within their 3 x 3 neighbourhood) are drawn from n x n
  // sub-pixel rays averaged in linear light with black for the misses, as a camera integrates a
  // pixel partly covered by the object; 1 = one ray per pixel centre everywhere.
  int edge_supersample = 2;
  // Worker threads; 0 = hardware concurrency.
  int threads = 0;
  // Whose cells texture the mesh (a multi-light model holds one cell per triangle and light);
  // -1 = the model's first light. The coefficient source must give rows of that light's cells.
  int light_id = -1;
};

SynthImage RenderView(const SynthModel& m, const Pose3& cam_from_world, const Intrinsics& K,
                      const CoefficientSource& coefficients, const RenderOptions& options = {});

}  // namespace er
