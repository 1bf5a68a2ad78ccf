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
#include "host/synth/compress_job.h"

namespace er {

int RunCompress(int argc, char** argv) {
  std::string dataset, mesh_path, poses_path, log_level = "info", mean = "texel", quant = "q8",
      cell_size = "fixed", chroma = "411";
  int light = kAllLights;
  bool json = false, no_eval = false;
  CompressJobOptions o;
  CLI::App app{"Cut every colour frame into cells (one per mesh triangle), compress each cell's "
               "image sequence in its own eigenspace, write the model, then synthesise every "
               "captured pose from the model and compare it with the real image.",
               "etex compress"};
  app.add_option("dataset", dataset, "the capture folder")->required();
  app.add_option("--mesh", mesh_path, "triangle mesh (PLY), e.g. DATASET/ground_truth/mesh.ply")->required();
  app.add_option("--poses", poses_path, "poses file, e.g. DATASET/ground_truth/poses.json")->required();
  app.add_option("--out", o.out, "the model file to write (.etex)")->required();
  app.add_flag("--json", json, "print the metrics as one JSON object (also written to OUT.json)");
  app.add_option("--eigenratio", o.compress.eigen.eigenratio, "eigen ratio threshold T (Eq. 13)")
      ->capture_default_str();
  app.add_option("--mean", mean, "mean removed per cell: texel (per-texel) | scalar (the paper's E)")
      ->capture_default_str();
  app.add_option("--quant", quant, "storage of V and G: f32 | f32z | q16 | q8")->capture_default_str();
  // On the default simulated capture (GT mesh and poses, q8, format v3): 0.3 gives 8.0 MB at 1.437
  // error per pixel, 0.6 gives 6.0 MB at 1.549 and 1.0 gives 5.3 MB at 1.780 (float32: 1.391). 0.6
  // leaves a margin below issue 3's 1.6 (0.7: 1.597; docs/cells.md, "Model size").
  o.write.quant_error = 0.6;
  app.add_option("--quant-error", o.write.quant_error,
                 "q8/q16: RMS error per value (0..255) quantising V and G may add; coarser steps for "
                 "low-variance dimensions (0: steps from the code width alone)")
      ->capture_default_str();
  app.add_option("--zstd-level", o.write.zstd_level,
                 "zstd level of the model body, 1..22 (19: about 7 % smaller than 9, but a 20-30 s write "
                 "on the default capture against 2 s)")
      ->check(CLI::Range(1, 22))
      ->capture_default_str();
  app.add_option("--export-cells", o.export_cells,
                 "also write every cell matrix (first light) to this folder as .npy + index.json, the input "
                 "of bench_eigen --in");
  app.add_option("--cell-size", cell_size,
                 "fixed (the paper: from the largest triangle) | adaptive (per triangle) | chart (one cell per "
                 "chart of neighbouring triangles, one texel grid across them; --texel-px 0.85 suits it)")
      ->capture_default_str();
  app.add_option("--chart-normal-dot", o.cells.chart.normal_dot,
                 "chart mode: a triangle joins a chart when its normal . the seed's is at least this")
      ->capture_default_str();
  app.add_option("--chart-max-faces", o.cells.chart.max_faces, "chart mode: triangles per chart at most")
      ->capture_default_str();
  app.add_option("--chart-gutter", o.cells.chart.gutter,
                 "chart mode: texels this many grid steps around a chart's triangles (1.42 keeps every bilinear "
                 "square whole)")
      ->capture_default_str();
  auto* texel_opt = app.add_option("--texel-px", o.cells.texel_px,
                                   "pixels per texel step at a triangle's largest projection (chart cells: 0.85)")
                        ->capture_default_str();
  app.add_option("--max-side", o.cells.max_side, "largest cell side S")->capture_default_str();
  app.add_option("--chroma", chroma, "chroma layout: 411 (the paper) | 444")->capture_default_str();
  auto* visible_opt = app.add_option("--min-visible", o.cells.min_visible,
                                     "fraction of a cell's texels that must be visible for a pose to give it a row "
                                     "(chart cells: 0.1; a chart is often half seen, and a pose without a row is "
                                     "drawn from its neighbour's)")
                          ->capture_default_str();
  app.add_option("--unmix", o.cells.unmix_subsamples,
                 "un-mix silhouette pixels from the black backdrop before sampling them: n x n "
                 "sub-pixel rays per silhouette pixel (0: sample pixels as they are; use 0 for a lit backdrop)")
      ->capture_default_str();
  app.add_option("--impute-iters", o.cells.impute_iters, "low-rank imputation rounds for occluded texels")
      ->capture_default_str();
  auto* light_opt = app.add_option("--light", light,
                                   "compress only this light's colour frames (default: every light, each on its own)");
  app.add_option("--threads", o.compress.threads, "worker threads (0: all cores)")->capture_default_str();
  app.add_option("--memory-mb", o.cells.memory_mb, "memory for cell rows held at once")->capture_default_str();
  app.add_option("--synth-dir", o.synth_dir, "also write the synthesised frames here");
  app.add_flag("--no-eval", no_eval, "skip synthesising the captured poses (no error metrics)");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  o.compress.eigen.mean = ParseMeanMode(mean == "texel" ? "per-texel" : mean);
  o.write.encoding = ParseModelEncoding(quant);
  o.cells.cell_size = ParseCellSizeMode(cell_size);
  if (o.cells.cell_size == CellSizeMode::kChart) {
    if (texel_opt->count() == 0) o.cells.texel_px = 0.85;
    if (visible_opt->count() == 0) o.cells.min_visible = 0.1;
  }
  o.cells.chroma = ParseChromaLayout(chroma.c_str());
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
