#pragma once
// Relighting by summation (the paper's section 4.3): light is additive, so the object under
// several lights is the weighted sum of its images under each light alone. Each light's
// synthesis is rendered from that light's own cells, then the images are summed.
//
// Where the sum is taken: in linear light by default. The rig's cameras (and the simulated one)
// write sRGB-encoded 8-bit values, which are not proportional to light: 100 + 100 in code values
// is not what two lights of 100 each give (that is ~136). The paper sums its camera's values as
// they come, which is right for a linear camera; kValues keeps that for linear-response data.
// Either way the result is clamped to 0..255.
//
// A light-independent term (room light; the simulator's ambient) is in every single-light image,
// so a sum of n of them counts it n times: give the ambient-only image a negative weight, or
// capture in the dark, as the paper does.
#include <string>
#include <vector>

#include "common/srgb.h"
#include "common/geometry.h"
#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"

namespace er {

enum class LightSumSpace {
  kLinear,  // decode sRGB, sum, encode (physically additive for sRGB cameras)
  kValues,  // sum the 0..255 values as they are (a linear camera, the paper's sum)
};
// "linear" | "values"; throws er::Error (kInvalidArgument) otherwise.
LightSumSpace ParseLightSumSpace(const std::string& name);
const char* LightSumSpaceName(LightSumSpace s);

// Weighted sum of images of the same size: rgb = clamp(sum w_i img_i), alpha = max, source =
// the largest PixelSource (so "approximate" anywhere stays visible). Weights may be negative
// (to take off a shared ambient image) but must be finite. Throws er::Error on a size mismatch,
// a count mismatch, no images, or a non-finite weight.
SynthImage SumImages(const std::vector<SynthImage>& images, const std::vector<double>& weights,
                     LightSumSpace space = LightSumSpace::kLinear);

// Renders light `lights[i]` with `coefficients[i]` (each a source for that light's cells) and
// sums with `weights`. Lights are checked against the model before anything is rendered.
SynthImage RenderLightSum(const SynthModel& m, const Pose3& cam_from_world, const Intrinsics& K,
                          const std::vector<int>& lights, const std::vector<double>& weights,
                          const std::vector<const CoefficientSource*>& coefficients,
                          LightSumSpace space = LightSumSpace::kLinear, const RenderOptions& options = {});


}  // namespace er
