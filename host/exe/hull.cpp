// etex hull DATASET --out DIR [--poses P] [--voxels N] [--threshold T] [--triangles N] [--json]
#include <cstdio>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/mesh.h"
#include "host/exe/commands.h"
#include "host/hull/hull.h"

namespace er {

int RunHull(int argc, char** argv) {
  std::string dir, out_dir, log_level = "warn";
  bool json = false;
  HullOptions o;
  CLI::App app{"Visual hull from calibrated colour frames: silhouettes by threshold and morphology, voxel "
               "carving, marching cubes, Taubin smoothing, quadric decimation. Writes DIR/mesh.ply (binary, "
               "normals) and DIR/hull.json (voxels, seconds, per-view IoU of the hull's projection).",
               "etex hull"};
  app.add_option("dataset", dir, "the capture folder")->required();
  app.add_option("--out", out_dir, "folder for mesh.ply and hull.json")->required();
  app.add_option("--poses", o.poses, "poses JSON (default: DATASET/etex/poses.json, else ground_truth/poses.json)");
  app.add_option("--voxels", o.voxels, "fine grid voxels per side")->check(CLI::Range(8, 1024))->capture_default_str();
  app.add_option("--threshold", o.silhouette.threshold, "silhouette: brightest channel above this (0..1)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--dilate", o.silhouette.dilate_px, "silhouette closing: dilate radius (pixels)")->capture_default_str();
  app.add_option("--erode", o.silhouette.erode_px, "silhouette closing: erode radius (pixels)")->capture_default_str();
  app.add_option("--triangles", o.surface.triangles, "decimation target (0: keep all)")->capture_default_str();
  app.add_option("--smooth", o.surface.smooth_iterations, "Taubin smoothing passes")->capture_default_str();
  app.add_option("--backdrop", o.backdrop,
                 "a calibration capture with a backdrop pass (the empty table at the colour pass's stops): "
                 "silhouettes against it instead of the threshold");
  app.add_flag("--all-views", o.all_views, "carve with every view, also those the data set marks as bad silhouettes");
  app.add_flag("--json", json, "print hull.json on stdout");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  ThrowIfError(o.Check());
  if (!std::filesystem::is_directory(dir)) {
    std::fprintf(stderr, "etex hull: %s: no such folder\n", dir.c_str());
    return kExitUsage;
  }

  const HullResult r = BuildHull(dir, o);
  ThrowIfError(MakeDirs(out_dir));
  ThrowIfError(WriteMeshPly(out_dir + "/mesh.ply", r.mesh));
  const nlohmann::json j = r.ToJson();
  ThrowIfError(WriteFileAtomic(out_dir + "/hull.json", j.dump(1) + "\n"));
  if (json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("hull of %zu views: %d^3 voxels of %.3g mm, %zu triangles; IoU mean %.4f min %.4f (carved views), "
                "%.2f s\nmesh: %s/mesh.ply\n",
                r.views.size(), r.grid, r.voxel * 1e3, r.mesh.faces.size(), r.mean_iou, r.min_iou, r.seconds,
                out_dir.c_str());
  }
  return kExitOk;
}

}  // namespace er
