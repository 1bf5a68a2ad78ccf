#pragma once
// A cell model ready to render: the model, its mesh (checked against the model's mesh CRC), a
// ray caster, and per (triangle, light) the model cell that textures it. A cell record's light
// is the light of its poses (compress writes one record per triangle and light).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/raycast/ray_caster.h"
#include "host/cells/cell_layout.h"
#include "host/cells/cell_model_meta.h"
#include "host/cells/chart_atlas.h"
#include "host/eigen/model_file.h"

namespace er {

struct SynthModel {
  Model model;
  CellModelMeta meta;
  TriMesh mesh;
  std::unique_ptr<RayCaster> caster;
  std::vector<std::int32_t> cell_of_face;  // of the first light (the only one, usually): model.cells index, -1: none
  std::vector<std::vector<std::int32_t>> cell_of_face_by_light;  // [LightIndex(id)][face]
  std::vector<int> light_of_cell;          // light id of each model cell
  std::vector<CellLayout> layouts;         // one per model cell (triangle cells)
  std::vector<int> texels;                 // N of each model cell
  std::unique_ptr<ChartAtlas> atlas;       // chart cells: the charts, grown again from the meta

  // Takes the model; reads the mesh from `mesh_path` ("" = the path in the meta) and refuses
  // one whose CRC differs from the meta's. Throws er::Error.
  static std::unique_ptr<SynthModel> Open(Model model, const std::string& mesh_path = "");
  // The same with the mesh in memory (tests), not checked against the meta's CRC.
  static std::unique_ptr<SynthModel> Open(Model model, TriMesh mesh);

  // Index of the captured pose whose table angle is nearest `deg` (circularly); of light
  // `light_id` only when >= 0.
  std::size_t NearestPose(double deg, int light_id = -1) const;

  // Light ids of the model (meta.lights), ascending.
  const std::vector<int>& lights() const { return meta.lights; }
  // Position of `light_id` in lights(); -1 gives 0 (the first light). Throws er::Error
  // (kInvalidArgument) for a light the model does not hold.
  std::size_t LightIndex(int light_id) const;
  // The face -> cell table of a light (-1: the first).
  const std::vector<std::int32_t>& CellOfFace(int light_id) const {
    return cell_of_face_by_light[LightIndex(light_id)];
  }
};

}  // namespace er
