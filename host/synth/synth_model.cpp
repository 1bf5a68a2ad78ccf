#include "host/synth/synth_model.h"

#include <algorithm>
#include <cmath>
#include <span>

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
  for (const CellFrame& f : s->meta.poses)
    if (std::find(s->meta.lights.begin(), s->meta.lights.end(), f.light_id) == s->meta.lights.end())
      throw Error("model pose seq " + std::to_string(f.seq) + " has light " + std::to_string(f.light_id) +
                  ", not one of the model's lights", Code::kDataLoss);
  s->cell_of_face_by_light.assign(s->meta.lights.size(), std::vector<std::int32_t>(s->mesh.faces.size(), -1));
  s->layouts.reserve(s->model.cells.size());
  s->light_of_cell.reserve(s->model.cells.size());
  const bool charts = s->meta.cell_size == CellSizeMode::kChart;
  if (charts) s->atlas = std::make_unique<ChartAtlas>(BuildChartAtlas(s->mesh, s->meta.poses, s->meta.chart));
  const std::size_t ids = charts ? s->atlas->charts.size() : s->mesh.faces.size();
  for (std::size_t c = 0; c < s->model.cells.size(); ++c) {
    const ModelCell& cell = s->model.cells[c];
    if (cell.cell_id >= ids)
      throw Error("model cell " + std::to_string(cell.cell_id) + " beyond the mesh's " +
                  (charts ? "charts (" : "faces (") + std::to_string(ids) + ")", Code::kDataLoss);
    if (cell.extra.empty() || cell.extra[0] < 1)
      throw Error("model cell " + std::to_string(cell.cell_id) + " has no " + (charts ? "N" : "side S") +
                  " in extra[0]", Code::kDataLoss);
    CellLayout L{charts ? 1 : cell.extra[0], s->meta.chroma};
    const int D = charts ? s->atlas->charts[cell.cell_id].dims() : L.dims();
    const int N = charts ? static_cast<int>(s->atlas->charts[cell.cell_id].texels.size()) : L.texels();
    if (D != cell.basis.dims() || (charts && N != cell.extra[0]))
      throw Error("model cell " + std::to_string(cell.cell_id) + ": D = " + std::to_string(cell.basis.dims()) +
                  " does not match its " + (charts ? "chart (D = " + std::to_string(D) + ")" : "S = " + std::to_string(L.S)),
                  Code::kDataLoss);
    if (cell.poses.empty())
      throw Error("model cell " + std::to_string(cell.cell_id) + " has no poses", Code::kDataLoss);
    const int light = s->meta.poses.at(cell.poses[0]).light_id;
    for (std::uint32_t p : cell.poses)
      if (s->meta.poses.at(p).light_id != light)
        throw Error("model cell " + std::to_string(cell.cell_id) + " mixes poses of several lights", Code::kDataLoss);
    std::vector<std::int32_t>& of_face = s->cell_of_face_by_light[s->LightIndex(light)];
    const std::int32_t own = static_cast<std::int32_t>(cell.cell_id);  // a triangle cell textures its own face
    for (std::int32_t f : charts ? std::span<const std::int32_t>(s->atlas->charts[cell.cell_id].faces)
                                 : std::span<const std::int32_t>(&own, 1)) {
      if (of_face[f] >= 0)
        throw Error("two model cells for " + std::string(charts ? "chart " : "triangle ") + std::to_string(cell.cell_id) +
                    " under light " + std::to_string(light), Code::kDataLoss);
      of_face[f] = static_cast<std::int32_t>(c);
    }
    s->layouts.push_back(L);
    s->texels.push_back(N);
    s->light_of_cell.push_back(light);
  }
  s->cell_of_face = s->cell_of_face_by_light.at(0);
  return s;
}

std::size_t SynthModel::LightIndex(int light_id) const {
  if (light_id < 0) return 0;
  const auto it = std::find(meta.lights.begin(), meta.lights.end(), light_id);
  if (it == meta.lights.end()) {
    std::string have;
    for (int l : meta.lights) have += (have.empty() ? "" : ", ") + std::to_string(l);
    throw Error("light " + std::to_string(light_id) + " is not in the model (lights: " + have + ")",
                Code::kInvalidArgument);
  }
  return static_cast<std::size_t>(it - meta.lights.begin());
}

std::size_t SynthModel::NearestPose(double deg, int light_id) const {
  std::size_t best = 0;
  double best_d = 1e30;
  for (std::size_t p = 0; p < meta.poses.size(); ++p) {
    if (light_id >= 0 && meta.poses[p].light_id != light_id) continue;
    double d = std::fmod(std::abs(meta.poses[p].table_angle_deg - deg), 360.0);
    d = std::min(d, 360.0 - d);
    if (d < best_d) best_d = d, best = p;
  }
  return best;
}

}  // namespace er
