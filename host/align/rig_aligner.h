#pragma once
// Rig-wide alignment: every colour frame is seen by the same camera about the same table axis,
//   cam_from_world(f) = cam_from_table * TableFromWorld(angle_f) * axis_from_world,
// so one search over cam_from_table (6 DoF), optionally the axis (axis_from_world: tilt about x
// and y, offset along x and y; 4 DoF) and one angle correction per frame maximises the summed
// mutual information of all frames.
#include <cstdint>
#include <optional>
#include <vector>

#include "common/geometry.h"
#include "host/align/align_image.h"
#include "host/align/align_options.h"
#include "host/align/frame_aligner.h"
#include "host/align/surface_pool.h"

namespace er {

struct RigState {
  Pose3 cam_from_table = Pose3::Identity();
  Pose3 axis_from_world = Pose3::Identity();  // where the true rotation axis lies (z of this frame)
  std::vector<double> angle_deg;              // per frame

  Pose3 CamFromWorld(std::size_t f) const {
    return cam_from_table * TableFromWorld(angle_deg[f]) * axis_from_world;
  }
  Pose3 TableFromWorldAt(std::size_t f) const { return TableFromWorld(angle_deg[f]) * axis_from_world; }
};

struct RigFrame {
  AlignImage* image = nullptr;
  Intrinsics k;
  // The frame's light (table frame) when the calibration records it; the light's uses (see
  // AlignOptions) apply only when every frame has one.
  std::optional<Vec3> light_table = std::nullopt;
};

struct RigResult {
  RigState state;
  std::vector<AlignResult> frames;  // per frame: pose, MI before/after; seconds = share of total
  int iterations = 0;
  double seconds = 0;
  bool converged = false;
};

// Throws er::Error when the state stops being finite.
RigResult AlignRig(const SurfacePool& pool, const std::vector<RigFrame>& frames, const RigState& initial,
                   const AlignOptions& o, std::uint64_t seed);

}  // namespace er
