// etex export DATASET --format colmap|nerf|gltf|stl|obj --out DIR [--mesh M] [--poses P]
//   [--model MODEL] [--angle DEG] [--light ID] [--texture-size PX] [--json]
#include <cstdio>

#include "host/exe/commands.h"
#include "host/export/export_job.h"

namespace er {

int RunExport(int argc, char** argv) {
  std::string log_level = "info", format;
  bool json = false;
  ExportOptions o;
  std::string formats_help;
  for (const ExportFormatRow& r : ExportFormats()) formats_help += std::string("\n  ") + r.name + ": " + r.what;
  CLI::App app{"Write the capture for other tools: a COLMAP model or a nerfstudio transforms.json of the aligned "
               "frames with their images, the mesh with a texture baked from the model as glTF binary or OBJ, or "
               "the mesh in millimetres as STL (docs/export.md)." + formats_help,
               "etex export"};
  app.add_option("dataset", o.dataset, "the capture folder")->required();
  app.add_option("--format", format, ExportFormatNames())->required();
  app.add_option("--out", o.out, "the output folder (created)")->required();
  app.add_option("--mesh", o.mesh,
                 "the mesh (default DATASET/etex/mesh.ply, else DATASET/ground_truth/mesh.ply; gltf, obj: the mesh "
                 "the model was cut from)");
  app.add_option("--poses", o.poses,
                 "colmap, nerf: the poses (default DATASET/etex/poses.json, else DATASET/ground_truth/poses.json)");
  app.add_option("--model", o.model, "gltf, obj: the model to bake the texture from (default DATASET/etex/model.etex)");
  app.add_option("--angle", o.bake.angle_deg, "gltf, obj: the table angle whose appearance is baked (degrees)")
      ->capture_default_str();
  app.add_option("--light", o.bake.light_id, "gltf, obj: whose cells (-1: the model's first light)")
      ->capture_default_str();
  app.add_option("--texture-size", o.bake.size, "gltf, obj: texture side in pixels")->capture_default_str();
  app.add_option("--threads", o.bake.threads, "worker threads (0: all cores)")->capture_default_str();
  app.add_flag("--json", json, "print the summary as JSON");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  o.format = ParseExportFormat(format);
  const nlohmann::json s = RunExport(o);
  if (json)
    std::printf("%s\n", s.dump(2).c_str());
  else
    std::printf("%s: %s\n", format.c_str(), s.dump().c_str());
  return kExitOk;
}

}  // namespace er
