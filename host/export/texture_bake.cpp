#include "host/export/texture_bake.h"

#include <cmath>
#include <numeric>

#include "host/cells/parallel.h"
#include "host/synth/cell_colours.h"

namespace er {

Status BakeOptions::Check() const {
  if (!std::isfinite(angle_deg)) return {Code::kInvalidArgument, "bake: the angle must be a finite number"};
  if (size < 16 || size > 16384) return {Code::kInvalidArgument, "bake: texture size must be 16..16384 px"};
  if (light_id < -1) return {Code::kInvalidArgument, "bake: light ids are >= 0 (-1: the first)"};
  if (threads < 0) return {Code::kInvalidArgument, "bake: threads must be >= 0"};
  return Status::Ok();
}

BakedTexture BakeTexture(const SynthModel& m, const BakeOptions& options) {
  ThrowIfError(options.Check());
  BakedTexture out{TriangleAtlas(m.mesh.faces.size(), options.size), {}, 0};
  std::vector<std::int32_t> faces(m.mesh.faces.size());
  std::iota(faces.begin(), faces.end(), 0);
  const InterpolatedCoefficients g(m, options.angle_deg, options.method, options.light_id);
  const CellColours cells(m, g, options.light_id, CellColours::CellsOfFaces(m, options.light_id, faces),
                          options.threads);
  for (std::int32_t c : m.CellOfFace(options.light_id)) out.faces_without_cell += c < 0;

  const int n = options.size;
  out.image.width = out.image.height = n;
  out.image.data.assign(static_cast<std::size_t>(n) * n * 3, 0);
  ParallelFor(static_cast<std::size_t>(n), options.threads, 8, [&](std::size_t y, int) {
    for (int x = 0; x < n; ++x) {
      std::size_t f = 0;
      float b1 = 0, b2 = 0, rgb[3];
      if (!out.atlas.Sample(x, static_cast<int>(y), f, b1, b2)) continue;
      std::uint8_t source = 0;
      cells.Colour(static_cast<std::int32_t>(f), b1, b2, rgb, source);
      std::uint8_t* o = out.image.At(x, static_cast<int>(y));
      for (int k = 0; k < 3; ++k) o[k] = static_cast<std::uint8_t>(std::lround(rgb[k]));
    }
  });
  return out;
}

}  // namespace er
