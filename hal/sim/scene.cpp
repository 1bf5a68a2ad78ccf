#include "hal/sim/scene.h"

#include <chrono>
#include <cmath>
#include <mutex>

#include "common/log.h"

#ifdef ER_HAVE_EMBREE
#include "hal/sim/default_object.h"
#include "hal/sim/obj_loader.h"
#include "hal/sim/renderer.h"
#include "hal/sim/sphere_object.h"
#endif

namespace er::hal::sim {

#ifdef ER_HAVE_EMBREE
namespace {

// The generated object never changes: build it once per process (tests make many worlds).
const TriMesh& DefaultMesh() {
  static std::once_flag once;
  static TriMesh mesh;
  std::call_once(once, [] { mesh = MakeDefaultObjectMesh(); });
  return mesh;
}

// A scene object as built: its mesh and its paint.
struct SceneObject {
  TriMesh mesh;
  std::unique_ptr<SurfaceTexture> texture;
};
using MakeObjectFn = Status (*)(const SimConfig& sim, SceneObject& out);

Status MakeDefaultObject(const SimConfig&, SceneObject& out) {
  out.mesh = DefaultMesh();
  out.texture = std::make_unique<DefaultObjectTexture>();
  return Status::Ok();
}

Status MakeSphereObject(const SimConfig& sim, SceneObject& out) {
  const Eigen::Vector2d centre(sim.object_offset_mm[0] * 1e-3, sim.object_offset_mm[1] * 1e-3);
  out.mesh = MakeSphereMesh(sim.object_scale, centre);
  out.texture = std::make_unique<SphereTexture>();
  return Status::Ok();
}

Status MakeObjObject(const SimConfig& sim, SceneObject& out) {
  LoadedObject obj;
  ER_RETURN_IF_ERROR(LoadObjObject(sim.object, sim.texture, sim.object_scale, obj).Prefixed("sim.object"));
  out.mesh = std::move(obj.mesh);
  out.texture = std::move(obj.texture);
  return Status::Ok();
}

struct ObjectKind {
  const char* name;        // sim.object's value; any other value is an OBJ file's path
  MakeObjectFn make;
  bool takes_offset;       // reads sim.object_offset_mm
};
constexpr ObjectKind kObjectKinds[] = {
    {"default", &MakeDefaultObject, false},
    {"sphere", &MakeSphereObject, true},
};
constexpr ObjectKind kObjKind{"obj", &MakeObjObject, false};

const ObjectKind& KindOf(const std::string& object) {
  for (const ObjectKind& k : kObjectKinds)
    if (object == k.name) return k;
  return kObjKind;
}

class RayCastScene final : public Scene {
 public:
  RayCastScene(TriMesh mesh, std::unique_ptr<SurfaceTexture> texture, std::vector<SceneLight> lights,
               ShadingParams shading, TableTop table, std::unique_ptr<BoardTexture> board)
      : mesh_(std::move(mesh)), texture_(std::move(texture)), lights_(std::move(lights)), shading_(shading),
        table_(table), board_(std::move(board)) {
    face_normals_.reserve(mesh_.faces.size());
    for (const auto& f : mesh_.faces) {
      const Eigen::Vector3f n =
          (mesh_.vertices[f[1]] - mesh_.vertices[f[0]]).cross(mesh_.vertices[f[2]] - mesh_.vertices[f[0]]);
      const float len = n.norm();
      face_normals_.push_back(len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ());
    }
  }
  Status Build() { return er::RayCaster::Create(mesh_, caster_); }

  const TriMesh& Mesh() const override { return mesh_; }
  const std::vector<SceneLight>& Lights() const override { return lights_; }
  std::vector<std::uint8_t> RenderColour(const RenderRequest& req) const override {
    return RenderColourImage(View(), req);
  }
  RangeScan ScanRange(const Pose3& scanner_from_world, const Intrinsics& grid, double noise_m_at_1m,
                      std::uint64_t seed) const override {
    return ScanRangeImage(View(), scanner_from_world, grid, noise_m_at_1m, seed);
  }

 private:
  SceneView View() const {
    return {mesh_, face_normals_, *texture_, *caster_, lights_, shading_, table_, board_.get()};
  }

  TriMesh mesh_;
  std::vector<Eigen::Vector3f> face_normals_;
  std::unique_ptr<SurfaceTexture> texture_;
  std::vector<SceneLight> lights_;
  ShadingParams shading_;
  TableTop table_;
  std::unique_ptr<BoardTexture> board_;
  std::unique_ptr<er::RayCaster> caster_;
};

}  // namespace
#endif  // ER_HAVE_EMBREE

bool SceneLaserOf(const RigConfig& config, const std::string& line, SceneLaser& out) {
  for (const SimConfig::Laser& l : config.sim.lasers) {
    if (l.line != line) continue;
    const std::vector<double>& p = l.plane_table;
    const Vec3 n(p[0], p[1], p[2]);
    out.origin_table = Vec3(l.origin_table[0], l.origin_table[1], l.origin_table[2]);
    out.normal_table = n.normalized();
    out.d = p[3] / n.norm();
    out.power = l.power;
    out.sigma_m = l.width_mm * 1e-3 / (2.0 * std::sqrt(2.0 * std::log(2.0)));  // from the FWHM
    out.colour = Vec3(l.colour[0], l.colour[1], l.colour[2]);
    return true;
  }
  return false;
}

Status MakeScene(const RigConfig& config, std::shared_ptr<const Scene>& out) {
#ifndef ER_HAVE_EMBREE
  (void)config;
  out.reset();
  return {Code::kUnsupported, "scene: this build has no renderer (configured with ER_WITH_SIM_RENDERER=OFF)"};
#else
  const auto t0 = std::chrono::steady_clock::now();
  const SimConfig& sim = config.sim;
  const ObjectKind& kind = KindOf(sim.object);
  if (!kind.takes_offset && (sim.object_offset_mm[0] != 0 || sim.object_offset_mm[1] != 0))
    return {Code::kInvalidArgument, "sim.object_offset_mm: only sim.object \"sphere\" takes an offset"};
  SceneObject object;
  ER_RETURN_IF_ERROR(kind.make(sim, object));
  std::vector<SceneLight> lights;
  for (const auto& l : sim.lights)
    lights.push_back({l.id, Vec3(l.position_table[0], l.position_table[1], l.position_table[2]), l.intensity});
  const TableTop table{sim.table.radius_m, sim.table.albedo, sim.table.lit};
  std::unique_ptr<BoardTexture> board;
  if (sim.board) {
    SimBoard b;
    ER_RETURN_IF_ERROR(LoadSimBoard(*sim.board, b));
    // About 0.2 mm texels for 20 mm squares: finer than a pixel at any working distance.
    ER_RETURN_IF_ERROR(BoardTexture::Create(b, 100, board));
  }
  auto scene = std::make_shared<RayCastScene>(std::move(object.mesh), std::move(object.texture), std::move(lights),
                                              ShadingParams{sim.ambient, sim.specular, sim.shininess}, table,
                                              std::move(board));
  ER_RETURN_IF_ERROR(scene->Build());
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  Log("sim")->debug("scene '{}': {} vertices, {} triangles, {} lights, built in {:.0f} ms", sim.object,
                    scene->Mesh().vertices.size(), scene->Mesh().faces.size(), scene->Lights().size(), ms);
  out = std::move(scene);
  return Status::Ok();
#endif
}

}  // namespace er::hal::sim
