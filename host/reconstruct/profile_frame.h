#pragma once
// A line-laser profile as a range frame of a dataset, until the firmware's own form lands:
//   pixel_format  "PLY-PROFILE"
//   file          a PLY point cloud (common/mesh.h layout, no faces): vertices = the points in
//                 the camera frame (metres), reflectance = the stripe intensity (0..1)
//   tag           measured_angle_deg = the table angle; light_id = the laser's index (the light
//                 that was on); width = the point count, height = 1
#include <cstdint>
#include <string>
#include <vector>

#include "common/dataset.h"
#include "host/reconstruct/laser_profile.h"

namespace er {

inline constexpr const char* kProfileFrameFormat = "PLY-PROFILE";

std::vector<std::uint8_t> ProfileFrameBytes(const LaserProfile& profile);
// Throws er::Error naming the file when it cannot be read or the tag does not fit it.
LaserProfile ReadProfileFrame(const Dataset& dataset, const FrameTag& tag);

}  // namespace er
