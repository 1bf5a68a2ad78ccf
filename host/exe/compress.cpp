// etex compress DATASET --mesh M --poses P --out MODEL [--json] [--eigenratio T] [--mean ...]
//   [--quant ...] [--cell-size fixed|adaptive|chart] [--light ID]: cells, per-cell eigenspaces, the
// model file, and the metrics of every captured pose synthesised back from it. Without --light a
// capture under several lights gives one model holding each light's own cells.
#include <cstdio>
#include <fstream>

#include "common/atomic_file.h"
#include "common/log.h"
#include "host/cells/cell_frames.h"
#include "host/exe/commands.h"
#include "host/exe/model_cli.h"
#include "host/synth/compress_job.h"

namespace er {

int RunCompress(int argc, char** argv) {
  std::string dataset, mesh_path, poses_path, log_level = "info";
  int light = kAllLights;
  bool json = false, no_eval = false;
  CompressJobOptions o;
  ModelCli model;
  CLI::App app{"Cut every colour frame into cells (one per mesh triangle, or per chart of triangles with "
               "--cell-size chart), compress each cell's "
               "image sequence in its own eigenspace, write the model, then synthesise every "
               "captured pose from the model and compare it with the real image.",
               "etex compress"};
  app.add_option("dataset", dataset, "the capture folder")->required();
  app.add_option("--mesh", mesh_path, "triangle mesh (PLY), e.g. DATASET/ground_truth/mesh.ply")->required();
  app.add_option("--poses", poses_path, "poses file, e.g. DATASET/ground_truth/poses.json")->required();
  app.add_option("--out", o.out, "the model file to write (.etex)")->required();
  app.add_flag("--json", json, "print the metrics as one JSON object (also written to OUT.json)");
  model.Add(app, o);
  app.add_option("--export-cells", o.export_cells,
                 "also write every cell matrix (first light) to this folder as .npy + index.json, the input "
                 "of bench_eigen --in");
  auto* light_opt = app.add_option("--light", light,
                                   "compress only this light's colour frames (default: every light, each on its own)");
  app.add_option("--threads", o.compress.threads, "worker threads (0: all cores)")->capture_default_str();
  app.add_option("--synth-dir", o.synth_dir, "also write the synthesised frames here");
  app.add_flag("--no-eval", no_eval, "skip synthesising the captured poses (no error metrics)");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  model.Apply(o);
  o.cells.threads = o.compress.threads;
  o.evaluate = !no_eval;
  ThrowIfError(o.Check());
  if (light_opt->count() > 0 && light < 0) {
    std::fprintf(stderr, "etex compress: --light %d: light ids are >= 0\n", light);
    return kExitUsage;
  }

  TriMesh mesh;
  ThrowIfError(ReadMeshPly(mesh_path, mesh));
  ThrowIfError(mesh.Validate(mesh_path));
  const std::vector<CellFrame> frames = LoadCellFrames(dataset, poses_path, light);
  Log("compress")->info("{} frames, {} triangles", frames.size(), mesh.faces.size());
  const nlohmann::json j = RunCompressJob(mesh, mesh_path, frames,
                                          [&](std::size_t i) { return LoadFrameImage(frames[i]); }, o);
  const std::string text = j.dump(2);
  ThrowIfError(WriteFileAtomic(o.out + ".json", text));
  if (json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("cells %d  poses %d  avg_dims %.3f  compression %.2f:1  essential %.2f:1  "
                "error/pixel %s  PSNR %s dB  %.1f s  peak %.0f MB\n",
                j["cells"].get<int>(), j["poses"].get<int>(), j["avg_dims"].get<double>(),
                j["compression_ratio"].get<double>(), j["essential_ratio"].get<double>(),
                j["error_per_pixel"].is_null() ? "-" : std::to_string(j["error_per_pixel"].get<double>()).c_str(),
                j["psnr_db"].is_null() ? "-" : std::to_string(j["psnr_db"].get<double>()).c_str(),
                j["seconds"].get<double>(), j["peak_rss_mb"].get<double>());
    if (j["lights"].size() > 1)
      for (const auto& l : j["lights"])
        std::printf("  light %d: cells %d  poses %d  avg_dims %.3f  compression %.2f:1  essential %.2f:1  "
                    "error/pixel %s  PSNR %s dB\n",
                    l["light_id"].get<int>(), l["cells"].get<int>(), l["poses"].get<int>(), l["avg_dims"].get<double>(),
                    l["compression_ratio"].get<double>(), l["essential_ratio"].get<double>(),
                    l["error_per_pixel"].is_null() ? "-" : std::to_string(l["error_per_pixel"].get<double>()).c_str(),
                    l["psnr_db"].is_null() ? "-" : std::to_string(l["psnr_db"].get<double>()).c_str());
  }
  return kExitOk;
}

}  // namespace er
