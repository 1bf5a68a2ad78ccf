#pragma once
// A cell model ready to render: the model, its mesh (checked against the model's mesh CRC), a
// ray caster, and per triangle the model cell that textures it.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/raycast/ray_caster.h"
#include "host/cells/cell_layout.h"
#include "host/cells/cell_model_meta.h"
#include "host/eigen/model_file.h"

namespace er {

struct SynthModel {
  Model model;
  CellModelMeta meta;
  TriMesh mesh;
  std::unique_ptr<RayCaster> caster;
  std::vector<std::int32_t> cell_of_face;  // model.cells index, -1: the triangle has no cell
  std::vector<CellLayout> layouts;         // one per model cell

  // Takes the model; reads the mesh from `mesh_path` ("" = the path in the meta) and refuses
  // one whose CRC differs from the meta's. Throws er::Error.
  static std::unique_ptr<SynthModel> Open(Model model, const std::string& mesh_path = "");
  // The same with the mesh in memory (tests), not checked against the meta's CRC.
  static std::unique_ptr<SynthModel> Open(Model model, TriMesh mesh);

  // Index of the captured pose whose table angle is nearest `deg` (circularly).
  std::size_t NearestPose(double deg) const;
};

}  // namespace er
