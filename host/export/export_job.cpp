#include "host/export/export_job.h"

#include <filesystem>

#include "common/atomic_file.h"
#include "common/log.h"
#include "host/eigen/model_file.h"

namespace er {
namespace fs = std::filesystem;
namespace {

// The first path that exists, else the first (so the error names what was looked for).
std::string FirstExisting(const std::vector<std::string>& paths) {
  std::error_code ec;
  for (const std::string& p : paths)
    if (fs::exists(p, ec)) return p;
  return paths.front();
}

}  // namespace

Status ExportOptions::Check() const {
  if (dataset.empty()) return {Code::kInvalidArgument, "export: no dataset"};
  if (out.empty()) return {Code::kInvalidArgument, "export: no output folder (--out)"};
  if (ExportFormatInfo(format).needs_texture) return bake.Check();
  return Status::Ok();
}

ExportOptions ExportOptions::Resolved() const {
  ExportOptions o = *this;
  if (o.mesh.empty() && !ExportFormatInfo(format).needs_texture)
    o.mesh = FirstExisting({dataset + "/etex/mesh.ply", dataset + "/ground_truth/mesh.ply"});
  if (o.poses.empty()) o.poses = FirstExisting({dataset + "/etex/poses.json", dataset + "/ground_truth/poses.json"});
  if (o.model.empty()) o.model = dataset + "/etex/model.etex";
  return o;
}

nlohmann::json RunExport(const ExportOptions& options) {
  ThrowIfError(options.Check());
  const ExportOptions o = options.Resolved();
  const ExportFormatRow& row = ExportFormatInfo(o.format);
  std::error_code ec;
  if (!fs::is_directory(o.dataset, ec)) throw Error(o.dataset + ": no such folder", Code::kNotFound);

  ExportInputs in;
  in.dataset = o.dataset;
  nlohmann::json inputs = nlohmann::json::object();
  if (row.needs_texture) {
    // The model's own mesh (checked against its CRC), so every triangle has its cell.
    std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(o.model), o.mesh);
    inputs["mesh"] = o.mesh.empty() ? m->meta.mesh_path : o.mesh;
    in.texture = BakeTexture(*m, o.bake);
    in.texture_angle_deg = o.bake.angle_deg;
    in.mesh = m->mesh;
    inputs["model"] = o.model;
    inputs["texture"] = {{"angle_deg", o.bake.angle_deg}, {"size", o.bake.size},
                         {"tile_px", in.texture->atlas.tile()},
                         {"faces_without_cell", in.texture->faces_without_cell}};
  } else {
    ThrowIfError(ReadMeshPly(o.mesh, in.mesh));
    inputs["mesh"] = o.mesh;
  }
  const std::string mesh_name = inputs["mesh"].get<std::string>();
  ThrowIfError(in.mesh.Validate(mesh_name));
  if (in.mesh.faces.empty()) throw Error(mesh_name + ": the mesh has no triangles");
  if (row.needs_poses) {
    ThrowIfError(ReadPoses(o.poses, in.poses));
    if (in.poses.frames.empty()) throw Error(o.poses + ": no frames");
    inputs["poses"] = o.poses;
  }
  ThrowIfError(MakeDirs(o.out));
  nlohmann::json summary = row.write(in, o.out);
  summary["format"] = row.name;
  summary["out"] = o.out;
  summary["inputs"] = inputs;
  Log("export")->info("{}: {} from {}", row.name, o.out, o.dataset);
  return summary;
}

}  // namespace er
