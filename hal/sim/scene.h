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

// A line laser that is on: a point source fanning a thin sheet (a Gaussian profile across the
// plane) in the fixed frame.
struct SceneLaser {
  Vec3 origin_table = Vec3::Zero();  // the source
  Vec3 normal_table = Vec3::UnitX(); // the sheet's plane n.X + d = 0 (unit n), through origin
  double d = 0.0;
  double power = 1.0;                // linear irradiance mid-sheet, square on, at |origin|
  double sigma_m = 0.0004;           // the profile's standard deviation across the plane
  Vec3 colour = Vec3(1, 0.04, 0.02); // relative RGB
};

// The turntable's top: a matte disc in the plane z = 0, centred on the axis.
struct TableTop {
  double radius_m = 0.0;             // 0: none
  double albedo = 0.04;
  bool lit = false;                  // false: it reflects laser light only
};

struct RenderRequest {
  Pose3 cam_from_world;             // includes the table angle
  Pose3 table_from_world;           // to place the fixed lights in the world frame
  Intrinsics intrinsics;
  std::vector<int> lights_on;       // ids of the lights that are switched on
  std::vector<SceneLaser> lasers_on;  // the lasers that are switched on
  // The calibration board's tilt index (sim.board.tilts_deg) while it stands on the table, and
  // the object is then off it; -1: no board, the object on the table.
  int board_tilt = -1;
  // What stands on the table or before the lens: the object (kNone), the board at board_tilt,
  // the white card (filling the view, evenly lit by any light that is on) or nothing (kBackdrop).
  Subject setup = Subject::kNone;
  // The sensor's vignetting, colour gains and response (sim.photometry).
  SimConfig::CameraPhotometry photometry;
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
  // An 8-bit RGB image, row-major, width*height*3; background black. The table top (when the
  // scene has one) is drawn too; range scans do not see it.
  virtual std::vector<std::uint8_t> RenderColour(const RenderRequest& req) const = 0;
  // An organised range image seen from scanner_from_world through `grid` (one ray per cell):
  // points in the scanner frame, reflectance from the surface texture, range-dependent noise.
  virtual RangeScan ScanRange(const Pose3& scanner_from_world, const Intrinsics& grid,
                              double noise_m_at_1m, std::uint64_t seed) const = 0;
};

// The simulated laser on line `line` of config.sim.lasers as the renderer takes it; false when
// there is none.
bool SceneLaserOf(const RigConfig& config, const std::string& line, SceneLaser& out);

// Builds the configured scene: config.sim.object is the generated default object, the reference
// sphere (hal/sim/sphere_object.h) or an OBJ file.
Status MakeScene(const RigConfig& config, std::shared_ptr<const Scene>& out);

}  // namespace er::hal::sim
