#pragma once
// Ray casting over the scene's mesh (Embree 3) and the two uses the simulated devices make of
// it: shading a colour image for the camera, sampling a range image for the scanner.
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "common/mesh.h"
#include "common/range_scan.h"
#include "common/raycast/ray_caster.h"
#include "common/status.h"
#include "hal/sim/board_texture.h"
#include "hal/sim/scene.h"
#include "hal/sim/scene_texture.h"

namespace er::hal::sim {

struct ShadingParams {
  double ambient = 0.08;
  double specular = 0.45;   // Blinn-Phong weight
  double shininess = 60.0;
};

// Everything the renderer reads; owned by the scene.
struct SceneView {
  const TriMesh& mesh;
  const std::vector<Eigen::Vector3f>& face_normals;  // unit, one per face
  const SurfaceTexture& texture;
  const er::RayCaster& caster;
  const std::vector<SceneLight>& lights;
  ShadingParams shading;
  TableTop table;
  const BoardTexture* board = nullptr;  // null: the scene has no calibration board
};

std::vector<std::uint8_t> RenderColourImage(const SceneView& view, const RenderRequest& req);
RangeScan ScanRangeImage(const SceneView& view, const Pose3& scanner_from_world, const Intrinsics& grid,
                         double noise_m_at_1m, std::uint64_t seed);

// Runs fn(row) for every row on a few threads (rows handed out one by one).
void ParallelRows(int rows, const std::function<void(int)>& fn);

// A counter-based generator: the same (seed, cell) always gives the same numbers, whatever
// thread draws them.
class CellRng {
 public:
  CellRng(std::uint64_t seed, std::uint64_t cell) : state_(Mix(seed * 0x9e3779b97f4a7c15ull ^ Mix(cell + 1))) {}
  double Uniform() {  // (0, 1)
    state_ = Mix(state_);
    return (static_cast<double>(state_ >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double Gaussian();

 private:
  static std::uint64_t Mix(std::uint64_t x) {  // splitmix64
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
  }
  std::uint64_t state_;
};

}  // namespace er::hal::sim
