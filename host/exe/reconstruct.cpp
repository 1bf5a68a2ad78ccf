// etex reconstruct DATASET [--out DIR] [--triangles N] [--json] [--truth MESH]: the 3D model
// from the capture's range pass, of whichever shape it is (host/reconstruct/range_pass.h).
#include <cstdio>

#include "common/dataset.h"
#include "common/log.h"
#include "host/exe/commands.h"
#include "host/reconstruct/range_pass.h"
#include "host/reconstruct/truth_score.h"

namespace er {

int RunReconstruct(int argc, char** argv) {
  std::string dataset, out, truth, log_level = "info";
  bool json = false;
  ReconstructOptions o;
  CLI::App app{"Build the 3D model from the capture's range pass, by its shape. Organised range "
               "grids: per-scan normals and filters, registration from the tags' table angles, "
               "checked by global registration (FPFH features, RANSAC), which places the scans "
               "without an angle or with one it contradicts; then pairwise point-to-plane ICP, "
               "pose graph, multi-view ICP. A scan nothing joins is named and left out. Line-laser profiles: "
               "one cloud placed by the calibration's cam_from_table (no registration), outlier "
               "and table removal, normals facing the camera. Then for both: Poisson surface, "
               "quadric decimation, normals and reflectance per vertex. Writes "
               "DIR/registration.json, DIR/mesh.ply and DIR/reconstruct.json. With a rig "
               "calibration the mesh is in the rig's world (table frame at angle 0), else in the "
               "first scan's frame.",
               "etex reconstruct"};
  app.add_option("dataset", dataset, "the capture folder")->required();
  app.add_option("--out", out, "output folder (default DATASET/etex)");
  app.add_option("--triangles", o.surface.triangles, "triangles after decimation")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", json, "print the report (poses, RMS residual per scan pair, mesh "
                               "figures, seconds) as one JSON object");
  app.add_option("--truth", truth,
                 "score the mesh against this reference mesh (same frame, e.g. "
                 "DATASET/ground_truth/mesh.ply), both ways on area samples, with the share of "
                 "the reference within 0.5 mm of ours: adds \"truth\" to the report");
  app.add_option("--threads", o.surface.threads, "worker threads of the multi-view ICP, and with --nondeterministic of Poisson (0: all cores)")
      ->capture_default_str();
  bool nondeterministic = false;
  app.add_flag("--nondeterministic", nondeterministic,
               "let Open3D's ICP and Poisson solver use every core too: faster on many cores, but the "
               "mesh can differ by a few triangles from run to run (default: one thread there, the "
               "same mesh every run)");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  if (out.empty()) out = dataset + "/etex";
  o.registration.multiview.threads = o.surface.threads;
  o.deterministic = !nondeterministic;

  Dataset d;
  if (Status s = OpenDataset(dataset, d, true); !s.ok()) {
    std::fprintf(stderr, "etex reconstruct: %s\n", s.message().c_str());
    return kExitUsage;
  }
  auto log = Log("reconstruct");
  for (const std::string& p : d.problems) log->warn("dataset: {}", p);
  TriMesh truth_mesh;
  if (!truth.empty()) ThrowIfError(ReadMeshPly(truth, truth_mesh));  // fail before the work

  const RangePassKind& kind = RangePassKindOf(d);
  log->info("range pass: {}", kind.Name());
  RangePassOutput rp = kind.Reconstruct(d, o);
  const ReconstructResult& r = rp.result;
  nlohmann::json& report = rp.report;
  if (!truth.empty()) {
    TruthScoreOptions so;
    if (rp.world_is_table) so.floor << 0.0, 0.0, 1.0, 0.0;  // the table top: not scored
    const TruthScore ts = ScoreAgainstTruth(r.mesh, truth_mesh, so);
    report["truth"] = TruthScoreJson(ts);
    report["truth"]["file"] = truth;
    log->info("against {}: ours to truth mean {:.3f} mm ({:.3f} % of {:.1f} mm), p95 {:.3f} mm; "
              "truth to ours mean {:.3f} mm, p95 {:.3f} mm, {:.2f} % within {:.2f} mm",
              truth, ts.ours_to_truth.mean * 1e3, ts.ours_to_truth.mean * 100 / ts.diagonal_m,
              ts.diagonal_m * 1e3, ts.ours_to_truth.p95 * 1e3, ts.truth_to_ours.mean * 1e3,
              ts.truth_to_ours.p95 * 1e3, 100.0 * ts.truth_covered, ts.near_m * 1e3);
  }
  WriteRangePassOutput(out, rp);
  log->info("{}: {} triangles, {} vertices, {:.1f} s", out + "/mesh.ply", r.mesh.faces.size(),
            r.mesh.vertices.size(), r.seconds);
  if (json) std::printf("%s\n", report.dump(2).c_str());
  return kExitOk;
}

}  // namespace er
