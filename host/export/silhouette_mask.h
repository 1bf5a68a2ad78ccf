#pragma once
// The mesh's silhouette in a view, by one ray per pixel centre through the camera model
// (distortion included): what the synthesised views cover, as the masks of a nerf export.
#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/raycast/ray_caster.h"

namespace er {

// width * height bytes, row-major: 255 where the ray meets the mesh, else 0.
std::vector<std::uint8_t> SilhouetteMask(const RayCaster& caster, const Pose3& cam_from_world, const Intrinsics& k);

// A one-channel 8-bit PNG, written atomically. Throws er::Error.
void WriteMaskPng(const std::string& path, const std::vector<std::uint8_t>& mask, int width, int height);

}  // namespace er
