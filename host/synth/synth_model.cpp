#include "host/synth/synth_model.h"

#include <cmath>

namespace er {

std::unique_ptr<SynthModel> SynthModel::Open(Model model, const std::string& mesh_path) {
  CellModelMeta meta = CellModelMeta::FromJson(model.meta);
  const std::string path = mesh_path.empty() ? meta.mesh_path : mesh_path;
  std::uint32_t crc = 0;
  std::uint64_t bytes = 0;
  FileChecksum(path, crc, bytes);
  if (crc != meta.mesh_crc32c || bytes != meta.mesh_bytes)
    throw Error(path + ": not the mesh the model was built on (CRC32C or size differ from " +
                meta.mesh_path + ")", Code::kInvalidArgument);
  TriMesh mesh;
  ThrowIfError(ReadMeshPly(path, mesh));
  return Open(std::move(model), std::move(mesh));
}

std::unique_ptr<SynthModel> SynthModel::Open(Model model, TriMesh mesh) {
  auto s = std::make_unique<SynthModel>();
  s->meta = CellModelMeta::FromJson(model.meta);
  s->model = std::move(model);
  s->mesh = std::move(mesh);
  if (s->meta.faces != s->mesh.faces.size())
    throw Error("model was built on a mesh of " + std::to_string(s->meta.faces) + " faces, this one has " +
                std::to_string(s->mesh.faces.size()));
  ThrowIfError(RayCaster::Create(s->mesh, s->caster));
  s->cell_of_face.assign(s->mesh.faces.size(), -1);
  s->layouts.reserve(s->model.cells.size());
  for (std::size_t c = 0; c < s->model.cells.size(); ++c) {
    const ModelCell& cell = s->model.cells[c];
    if (cell.cell_id >= s->mesh.faces.size())
      throw Error("model cell " + std::to_string(cell.cell_id) + " beyond the mesh's faces", Code::kDataLoss);
    if (cell.extra.empty() || cell.extra[0] < 1)
      throw Error("model cell " + std::to_string(cell.cell_id) + " has no side S in extra[0]", Code::kDataLoss);
    CellLayout L{cell.extra[0], s->meta.chroma};
    if (L.dims() != cell.basis.dims())
      throw Error("model cell " + std::to_string(cell.cell_id) + ": D = " + std::to_string(cell.basis.dims()) +
                  " does not match S = " + std::to_string(L.S), Code::kDataLoss);
    s->layouts.push_back(L);
    s->cell_of_face[cell.cell_id] = static_cast<std::int32_t>(c);
  }
  return s;
}

std::size_t SynthModel::NearestPose(double deg) const {
  std::size_t best = 0;
  double best_d = 1e30;
  for (std::size_t p = 0; p < meta.poses.size(); ++p) {
    double d = std::fmod(std::abs(meta.poses[p].table_angle_deg - deg), 360.0);
    d = std::min(d, 360.0 - d);
    if (d < best_d) best_d = d, best = p;
  }
  return best;
}

}  // namespace er
