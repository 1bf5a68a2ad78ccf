#include "host/synth/light_sum.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace er {

LightSumSpace ParseLightSumSpace(const std::string& name) {
  if (name == "linear") return LightSumSpace::kLinear;
  if (name == "values") return LightSumSpace::kValues;
  throw Error("light sum space \"" + name + "\" is not linear or values", Code::kInvalidArgument);
}

const char* LightSumSpaceName(LightSumSpace s) { return s == LightSumSpace::kLinear ? "linear" : "values"; }


SynthImage SumImages(const std::vector<SynthImage>& images, const std::vector<double>& weights,
                     LightSumSpace space) {
  if (images.empty()) throw Error("no images to sum", Code::kInvalidArgument);
  if (images.size() != weights.size())
    throw Error(std::to_string(weights.size()) + " weights for " + std::to_string(images.size()) + " images",
                Code::kInvalidArgument);
  for (double w : weights)
    if (!std::isfinite(w)) throw Error("light weights must be finite numbers", Code::kInvalidArgument);
  const int W = images[0].rgb.width, H = images[0].rgb.height;
  for (const SynthImage& s : images)
    if (s.rgb.width != W || s.rgb.height != H) throw Error("images to sum differ in size", Code::kInvalidArgument);
  // 256-entry decode table: the images are 8-bit.
  std::array<float, 256> decode{};
  for (int v = 0; v < 256; ++v)
    decode[static_cast<std::size_t>(v)] = space == LightSumSpace::kLinear ? SrgbToLinear255(static_cast<float>(v))
                                                                          : static_cast<float>(v);
  SynthImage out;
  out.rgb.width = W;
  out.rgb.height = H;
  const std::size_t P = static_cast<std::size_t>(W) * H;
  out.rgb.data.assign(P * 3, 0);
  out.alpha.assign(P, 0);
  out.source.assign(P, kPixelBackground);
  for (std::size_t p = 0; p < P; ++p) {
    for (int c = 0; c < 3; ++c) {
      double sum = 0;
      for (std::size_t i = 0; i < images.size(); ++i)
        sum += weights[i] * decode[images[i].rgb.data[3 * p + static_cast<std::size_t>(c)]];
      const float v = space == LightSumSpace::kLinear ? LinearToSrgb255(static_cast<float>(sum))
                                                      : static_cast<float>(std::clamp(sum, 0.0, 255.0));
      out.rgb.data[3 * p + static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(std::lround(v));
    }
    for (const SynthImage& s : images) {
      out.alpha[p] = std::max(out.alpha[p], s.alpha[p]);
      out.source[p] = std::max(out.source[p], s.source[p]);
    }
  }
  return out;
}

SynthImage RenderLightSum(const SynthModel& m, const Pose3& cam_from_world, const Intrinsics& K,
                          const std::vector<int>& lights, const std::vector<double>& weights,
                          const std::vector<const CoefficientSource*>& coefficients, LightSumSpace space,
                          const RenderOptions& options) {
  if (lights.empty()) throw Error("no lights to render", Code::kInvalidArgument);
  if (weights.size() != lights.size())
    throw Error(std::to_string(weights.size()) + " weights for " + std::to_string(lights.size()) + " lights",
                Code::kInvalidArgument);
  if (coefficients.size() != lights.size() ||
      std::any_of(coefficients.begin(), coefficients.end(), [](const CoefficientSource* c) { return !c; }))
    throw Error("one coefficient source per light is needed", Code::kInvalidArgument);
  for (int l : lights)
    if (l < 0) throw Error("light ids are >= 0, got " + std::to_string(l), Code::kInvalidArgument);
    else m.LightIndex(l);  // throws on a light the model does not hold
  for (double w : weights)
    if (!std::isfinite(w)) throw Error("light weights must be finite numbers", Code::kInvalidArgument);
  std::vector<SynthImage> images;
  for (std::size_t i = 0; i < lights.size(); ++i) {
    RenderOptions o = options;
    o.light_id = lights[i];
    images.push_back(RenderView(m, cam_from_world, K, *coefficients[i], o));
  }
  return SumImages(images, weights, space);
}

}  // namespace er
