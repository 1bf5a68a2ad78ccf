#pragma once
// The model's appearance at one table angle baked into a texture: every triangle's cell
// synthesised at the angle (coefficients interpolated in its eigenspace, as etex synth --angle
// does) and drawn into its tile of a TriangleAtlas. The appearance is the one the captured
// camera sees when the table stands at that angle: view-dependent effects stay as seen from it.
#include <string>

#include "common/image_io.h"
#include "common/status.h"
#include "host/export/triangle_atlas.h"
#include "host/synth/interp.h"
#include "host/synth/synth_model.h"

namespace er {

struct BakeOptions {
  // Table angle whose appearance is baked (degrees).
  double angle_deg = 0;
  // Whose cells (-1: the model's first light).
  int light_id = -1;
  // Texture side (pixels); the tiles are the largest that fit every triangle.
  int size = 2048;
  // Interpolation between captured poses.
  InterpMethod method = InterpMethod::kCubic;
  // Worker threads; 0 = hardware concurrency.
  int threads = 0;

  Status Check() const;
};

struct BakedTexture {
  TriangleAtlas atlas;
  RgbImage image;
  std::size_t faces_without_cell = 0;  // never seen under the light: their tiles are black
};

// Throws er::Error on bad options or an unknown light.
BakedTexture BakeTexture(const SynthModel& m, const BakeOptions& options);

}  // namespace er
