#pragma once
// What the aligner knows of a frame's light when the rig calibration records it
// (calibration.json $.lights[]): the light is fixed in the table frame, so at a table angle its
// world position (world = object frame) is world_from_table * position_table. With it the model
// can say where the image is in cast shadow, and what the surface's shading should be.
#include <map>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "host/align/align_options.h"
#include "host/align/surface_pool.h"

namespace er {

// calibration.json's $.lights[] (the file's own or under "calibration"): light id ->
// position_table (metres). Empty when the capture records none; throws er::Error naming the
// entry when one is malformed.
std::map<int, Vec3> ReadLightCalibration(const nlohmann::json& calibration);

// The light in the world frame at this table pose.
Vec3 LightInWorld(const Vec3& position_table, const Pose3& table_from_world);

// The predicted image intensity of a surface point lit by a point light (linear, before the
// camera's encoding): albedo (the laser reflectance, 1 without) * (ambient + falloff * max(0, n.l))
// plus a Blinn-Phong highlight with the camera at `eye_world`; only the ambient term when
// `shadowed`. Falloff is 1 at the table centre, as the simulated rig's (and a real lamp's) is.
double PredictedShading(const SurfacePoint& s, bool has_reflectance, const Vec3& light_world,
                        double light_dist2_at_centre, const Vec3& eye_world, const AlignOptions& o, bool shadowed);

}  // namespace er
