// etex eval-interp DATASET --mesh M --poses P [--train-step 12] [--test-step 3] [--method cubic]
//   [--json] [compress's cell and model options]: held-out interpolation against two image-based
//   baselines (host/synth/eval_interp.h).
#include <cstdio>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/log.h"
#include "host/cells/cell_frames.h"
#include "host/exe/commands.h"
#include "host/exe/model_cli.h"
#include "host/synth/eval_interp.h"

namespace er {

int RunEvalInterp(int argc, char** argv) {
  EvalInterpOptions o;
  std::string dataset, mesh_path, poses_path, work, method = "cubic", log_level = "info";
  ModelCli model;
  int light = -1;
  bool json = false;
  CLI::App app{"Compress only the frames every --train-step degrees, synthesise the held-out frames every "
               "--test-step degrees at their own poses from interpolated coefficients, and compare them with "
               "the real images; also score the nearest training view and the cross-fade of the two nearest, "
               "each re-projected onto the mesh.",
               "etex eval-interp"};
  app.add_option("dataset", dataset, "the capture folder")->required();
  app.add_option("--mesh", mesh_path, "triangle mesh (PLY)")->required();
  app.add_option("--poses", poses_path, "poses file")->required();
  app.add_option("--train-step", o.train_step_deg, "degrees between training frames")->capture_default_str();
  app.add_option("--test-step", o.test_step_deg, "degrees between evaluated frames")->capture_default_str();
  app.add_option("--method", method, "interpolation: linear | cubic")->capture_default_str();
  model.Add(app, o.compress);
  app.add_option("--light", light, "light id of the colour frames (-1: the only one)")->capture_default_str();
  app.add_option("--work", work, "folder for the training model (default DATASET/etex/eval-interp)");
  app.add_option("--threads", o.threads, "worker threads (0: all cores)")->capture_default_str();
  app.add_flag("--json", json, "print the result as one JSON object (also written to WORK/eval-interp.json)");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  o.method = ParseInterpMethod(method);
  model.Apply(o.compress);
  o.compress.compress.threads = o.compress.cells.threads = o.threads;
  if (work.empty()) work = (std::filesystem::path(dataset) / "etex" / "eval-interp").string();
  o.compress.out = (std::filesystem::path(work) / "train.etex").string();
  ThrowIfError(o.Check());

  TriMesh mesh;
  ThrowIfError(ReadMeshPly(mesh_path, mesh));
  ThrowIfError(mesh.Validate(mesh_path));
  const std::vector<CellFrame> frames = LoadCellFrames(dataset, poses_path, light);
  const nlohmann::json j =
      RunEvalInterp(mesh, mesh_path, frames, [&](std::size_t i) { return LoadFrameImage(frames[i]); }, o);
  ThrowIfError(WriteFileAtomic((std::filesystem::path(work) / "eval-interp.json").string(), j.dump(2)));
  if (json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("held out %d frames (%d training): PSNR interp %.2f dB, nearest %.2f dB, cross-fade %.2f dB; "
                "error per pixel interp %.3f, nearest %.3f, cross-fade %.3f; %.1f s\n",
                j["frames"].get<int>(), j["train_frames"].get<int>(), j["psnr_interp_db"].get<double>(),
                j["psnr_nearest_db"].get<double>(), j["psnr_crossfade_db"].get<double>(),
                j["error_per_pixel_interp"].get<double>(), j["error_per_pixel_nearest"].get<double>(),
                j["error_per_pixel_crossfade"].get<double>(), j["seconds"].get<double>());
  }
  return kExitOk;
}

}  // namespace er
