#pragma once
// The virtual scene: a textured, glossy triangle mesh on the turntable, fixed lights, and a
// renderer (Embree ray casting) that draws it for the camera and samples it for the scanner.
#include <array>
#include <memory>
#include <vector>

#include "common/geometry.h"
#include "common/mesh.h"
#include "common/range_scan.h"
#include "common/rig_config.h"
#include "common/status.h"

namespace er::hal::sim {

struct SceneLight {
  int id = 0;
  Vec3 position_table;  // fixed frame
  double intensity = 1.0;
};

struct RenderRequest {
  Pose3 cam_from_world;             // includes the table angle
  Pose3 table_from_world;           // to place the fixed lights in the world frame
  Intrinsics intrinsics;
  std::vector<int> lights_on;       // ids of the lights that are switched on
  double noise_sigma = 0;           // 0-255 scale
  std::uint64_t noise_seed = 0;
  int supersample = 1;
  double exposure_scale = 1.0;      // exposure * gain relative to the nominal
  std::array<double, 3> white_balance{1, 1, 1};
};

class Scene {
 public:
  virtual ~Scene() = default;
  // The object in the world frame, with per-vertex normals and reflectance (its ground truth).
  virtual const TriMesh& Mesh() const = 0;
  virtual const std::vector<SceneLight>& Lights() const = 0;
  // An 8-bit RGB image, row-major, width*height*3; background black.
  virtual std::vector<std::uint8_t> RenderColour(const RenderRequest& req) const = 0;
  // An organised range image seen from scanner_from_world through `grid` (one ray per cell):
  // points in the scanner frame, reflectance from the surface texture, range-dependent noise.
  virtual RangeScan ScanRange(const Pose3& scanner_from_world, const Intrinsics& grid,
                              double noise_m_at_1m, std::uint64_t seed) const = 0;
};

// Builds the configured scene: the generated default object or config.sim.object (an OBJ).
Status MakeScene(const RigConfig& config, std::shared_ptr<const Scene>& out);

}  // namespace er::hal::sim
