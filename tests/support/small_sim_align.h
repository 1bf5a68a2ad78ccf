#pragma once
// The small simulated rig (small_sim_json.h) as the alignment tests use it: a frame rendered at
// the recorded calibration under one light, and search options scaled to its 160x120 images.
#include <vector>

#include "common/image_io.h"
#include "common/rig_config.h"
#include "hal/sim/scene.h"
#include "host/align/align_options.h"

namespace er::test {

struct SmallSimFrame {
  hal::sim::RenderRequest request;  // table_from_world, cam_from_world, intrinsics, light
  RgbImage image;
};

// The frame at table angle `angle_deg`, light 0 on, lightly noisy.
inline SmallSimFrame RenderSmallSimFrame(const hal::sim::Scene& scene, const RigConfig& config, double angle_deg) {
  SmallSimFrame f;
  hal::sim::RenderRequest& r = f.request;
  r.table_from_world = TableFromWorld(angle_deg);
  r.cam_from_world = config.calibration.cam_from_table * r.table_from_world;
  r.intrinsics = config.calibration.camera;
  r.lights_on = {0};
  r.supersample = 2;
  r.noise_sigma = 0.8;
  r.noise_seed = 5;
  f.image = RgbImage{r.intrinsics.width, r.intrinsics.height, scene.RenderColour(r)};
  return f;
}

// Levels for 160x120 (a quarter of the default smoothing's reach), no coarse search.
inline AlignOptions SmallSimAlignOptions() {
  AlignOptions o;
  o.smoothing_px = {2, 1, 0.5, 0};
  o.iterations = {120, 120, 150, 150};
  o.rig_iterations = o.iterations;
  o.coarse_search = false;
  return o;
}

}  // namespace er::test
