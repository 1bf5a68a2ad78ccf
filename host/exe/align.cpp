// etex align DATASET --mesh M --out poses.json [--json] [--mode frame|rig] [--estimator parzen|histogram]
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "common/dataset.h"
#include "common/log.h"
#include "common/mesh.h"
#include "common/poses.h"
#include "host/align/align_stage.h"
#include "host/align/truth_error.h"
#include "host/exe/commands.h"

namespace er {

// The alignment options both `etex align` and `etex eval-align` take (eval_align.cpp uses it).
void AddAlignCliOptions(CLI::App& app, AlignOptions& o, std::string& mode, std::string& estimator) {
  app.add_option("--mode", mode, "frame: one 6-DoF search per frame; rig: one camera and table for all")
      ->check(CLI::IsMember({"frame", "rig"}))
      ->capture_default_str();
  app.add_option("--estimator", estimator,
                 "parzen: EMMA (Parzen windows, stochastic gradient); histogram: joint histogram + Nelder-Mead")
      ->check(CLI::IsMember({"parzen", "histogram"}))
      ->capture_default_str();
  app.add_flag("--reflectance,!--no-reflectance", o.use_reflectance,
               "use the laser reflectance as a model property (default: when the mesh has it)")
      ->capture_default_str();
  app.add_flag("--normal,!--no-normal", o.use_normal, "use the surface normal as a model property")
      ->capture_default_str();
  app.add_flag("--colour", o.use_colour, "image property: RGB instead of intensity (parzen only)");
  app.add_option("--samples", o.samples_a, "N_A = N_B: points per sample (parzen, per frame)")
      ->check(CLI::Range(8, 20000))
      ->capture_default_str();
  app.add_option("--rig-samples", o.rig_samples, "N_A = N_B per frame per rig iteration")
      ->check(CLI::Range(8, 20000))
      ->capture_default_str();
  app.add_option("--smoothing", o.smoothing_px, "image smoothing sigma (pixels) per level, coarse to fine")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--iterations", o.iterations, "gradient steps per level (frame mode)")->delimiter(',')->capture_default_str();
  app.add_option("--rig-iterations", o.rig_iterations, "gradient steps per level (rig mode)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--step", o.step_px, "parzen lambda, pixels per iteration per pixel of sigma")->capture_default_str();
  app.add_option("--step-decay", o.step_decay, "lambda falls to this fraction over each level")->capture_default_str();
  app.add_option("--average", o.average_fraction, "the final pose averages this last part of the finest level")
      ->capture_default_str();
  app.add_option("--converged", o.converged_px, "per-iteration drift (pixels/sigma) that ends a level (0: never)")
      ->capture_default_str();
  app.add_option("--min-facing", o.min_facing, "cosine below which oblique model points are left out")
      ->capture_default_str();
  app.add_option("--background", o.background_level, "background level 0..1 (negative: no background)")
      ->capture_default_str();
  app.add_option("--sharp-silhouette", o.sharp_silhouette_px, "levels smoothed up to this keep the silhouette sharp")
      ->capture_default_str();
  app.add_flag("--coarse,!--no-coarse", o.coarse_search,
               "global search (translation grid + Nelder-Mead on downsampled images) before the local one")
      ->capture_default_str();
  app.add_option("--coarse-range", o.coarse_range_px, "half-width of the coarse translation grid, pixels")
      ->capture_default_str();
  app.add_flag("--rig-axis", o.rig_axis, "rig mode: also solve for the table axis (tilt and offset)");
  app.add_option("--bins", o.histogram_bins, "histogram estimator: bins per axis")
      ->check(CLI::Range(8, 256))
      ->capture_default_str();
  app.add_flag("--light-shadows,!--no-light-shadows", o.light_shadows,
               "with a calibrated light (calibration.json $.lights): leave out points in its cast shadow")
      ->capture_default_str();
  app.add_flag("--light-shading,!--no-light-shading", o.light_shading,
               "with a calibrated light: its predicted shading as a model property")
      ->capture_default_str();
  app.add_option("--shading-ambient", o.shading_ambient, "predicted shading: ambient fraction")->capture_default_str();
  app.add_option("--shading-specular", o.shading_specular, "predicted shading: highlight weight (0: Lambertian)")
      ->capture_default_str();
  // A flag pair on a tri-state: neither given keeps kAuto.
  app.add_flag_callback("--silhouette", [&o] { o.silhouette = SilhouetteUse::kOn; },
                        "parzen: add the MI of in/out point pairs across the model's outline with the image's "
                        "object mask (default: in rig mode, and in frame mode without the reflectance)");
  app.add_flag_callback("--no-silhouette", [&o] { o.silhouette = SilhouetteUse::kOff; }, "leave the silhouette term out");
  app.add_option("--silhouette-weight", o.silhouette_weight, "the silhouette term's weight against the properties' MI")
      ->capture_default_str();
  app.add_option("--silhouette-offset", o.silhouette_offset_px,
                 "pairs sit at least this far (pixels) either side of the outline, more at wide smoothing")
      ->capture_default_str();
  app.add_option("--silhouette-smoothing", o.silhouette_min_sigma_px,
                 "the least smoothing (sigma, pixels) of the image the silhouette term reads")
      ->capture_default_str();
  app.add_option("--silhouette-level", o.silhouette_level,
                 "object above this level 0..1 for the silhouette term (negative: the data set's "
                 "$.import.object_level, as etex import middlebury writes, else --background's)")
      ->capture_default_str();
  app.add_option("--silhouette-pairs", o.silhouette_pairs, "in/out pairs per sample (A and B each)")
      ->check(CLI::Range(8, 20000))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of every random draw")->capture_default_str();
  app.add_option("--threads", o.threads, "frames aligned at once (frame mode)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
}

// Applies the parsed --mode / --estimator strings and the sample count pairing.
void FinishAlignCliOptions(AlignOptions& o, const std::string& mode, const std::string& estimator) {
  ParseAlignMode(mode, o.mode);
  ParseAlignEstimator(estimator, o.estimator);
  o.samples_b = o.samples_a;
}

int RunAlign(int argc, char** argv) {
  std::string dir, mesh_path, out_path, log_level = "warn";
  std::string mode = "frame", estimator = "parzen";
  bool json = false;
  AlignOptions o;
  CLI::App app{"Align every colour frame of a capture to the model by maximising mutual information "
               "(Viola-Wells EMMA): initial poses from the tagged table angles and the calibration recorded "
               "with the capture; writes cam_from_world, intrinsics, MI before/after, iterations and seconds "
               "per frame.",
               "etex align"};
  app.add_option("dataset", dir, "the capture folder")->required();
  app.add_option("--mesh", mesh_path, "the model: PLY with per-vertex normals and reflectance")->required();
  app.add_option("--out", out_path, "the poses JSON to write")->required();
  app.add_flag("--json", json, "print a JSON summary on stdout");
  AddAlignCliOptions(app, o, mode, estimator);
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  FinishAlignCliOptions(o, mode, estimator);
  ThrowIfError(o.Check());

  Dataset ds;
  if (Status s = OpenDataset(dir, ds, false); !s.ok()) {
    std::fprintf(stderr, "etex align: %s\n", s.message().c_str());
    return kExitUsage;
  }
  TriMesh mesh;
  if (Status s = ReadMeshPly(mesh_path, mesh); !s.ok()) {
    std::fprintf(stderr, "etex align: %s\n", s.message().c_str());
    return kExitUsage;
  }
  // Reflectance by default when the mesh has it; only an explicit --reflectance refuses a mesh
  // without (AlignModel says why).
  const bool reflectance_asked = app.get_option("--reflectance")->count() > 0 && o.use_reflectance;
  if (o.use_reflectance && mesh.reflectance.empty() && !reflectance_asked) {
    Log("align")->warn("mesh {} has no per-vertex reflectance: aligning with the surface normal alone", mesh_path);
    o.use_reflectance = false;
  }
  ThrowIfError(o.Check());
  const AlignModel model(std::move(mesh), o, mesh_path);
  const PosesFile poses = AlignDataset(ds, model, o, mesh_path);
  const std::filesystem::path parent = std::filesystem::path(out_path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  ThrowIfError(WritePoses(out_path, poses));

  const nlohmann::json& a = poses.extra["alignment"];
  double seconds = 0, gain = 0;
  int converged = 0;
  for (const nlohmann::json& f : a["frames"]) {
    seconds += f["seconds"].get<double>();
    gain += f["mi_after"].get<double>() - f["mi_before"].get<double>();
    converged += f["converged"].get<bool>() ? 1 : 0;
  }
  const std::size_t n = poses.frames.size();
  // With ground truth (a simulated rig's capture), how far the start and the result are from it.
  std::vector<Eigen::Vector3f> verts;
  {
    TriMesh truth_mesh;
    const TriMesh& src = ReadMeshPly(dir + "/ground_truth/mesh.ply", truth_mesh).ok() ? truth_mesh : model.mesh();
    const std::size_t stride = std::max<std::size_t>(1, src.vertices.size() / 5000);
    for (std::size_t i = 0; i < src.vertices.size(); i += stride) verts.push_back(src.vertices[i]);
  }
  const TruthError truth = ErrorAgainstTruth(ds, poses, verts);
  if (json) {
    std::printf("%s\n", nlohmann::json({{"out", out_path},
                                        {"mode", a["mode"]},
                                        {"estimator", a["estimator"]},
                                        {"frames", n},
                                        {"converged", converged},
                                        {"mean_mi_gain", gain / n},
                                        {"seconds_per_frame", seconds / n},
                                        {"seconds", seconds},
                                        {"rms_reprojection_vs_truth", truth.ToJson()}})
                            .dump(2)
                            .c_str());
  } else {
    std::printf("aligned %zu colour frames (%s mode, %s estimator): mean MI gain %.4f nats, %d converged, "
                "%.2f s per frame\nposes: %s\n",
                n, a["mode"].get<std::string>().c_str(), a["estimator"].get<std::string>().c_str(), gain / n,
                converged, seconds / n, out_path.c_str());
    if (truth.available) {
      const nlohmann::json t = truth.ToJson();
      std::printf("RMS reprojection error against the ground truth over %zu frames: start (calibration + tagged "
                  "angles) mean %.2f px, max %.2f px; aligned mean %.3f px, median %.3f px, max %.3f px (%.1f s)\n",
                  n, t["before"]["mean_px"].get<double>(), t["before"]["max_px"].get<double>(),
                  t["after"]["mean_px"].get<double>(), t["after"]["median_px"].get<double>(),
                  t["after"]["max_px"].get<double>(), seconds);
    }
  }
  return kExitOk;
}

}  // namespace er
