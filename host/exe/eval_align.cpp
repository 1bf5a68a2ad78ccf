// etex eval-align DATASET [--trials N] [--json] [--modes frame,rig] [--estimator ...]
//                 [--mesh M] [--views SEQ,...] [--good-views]
#include <cstdio>

#include "common/dataset.h"
#include "host/align/eval_align.h"
#include "host/exe/commands.h"

namespace er {

// Defined in align.cpp: the options the two alignment commands share.
void AddAlignCliOptions(CLI::App& app, AlignOptions& o, std::string& mode, std::string& estimator);
void FinishAlignCliOptions(AlignOptions& o, const std::string& mode, const std::string& estimator);

int RunEvalAlign(int argc, char** argv) {
  std::string dir, log_level = "warn", mode_unused = "frame", estimator = "parzen";
  std::vector<std::string> modes{"frame", "rig"};
  bool json = false;
  EvalAlignOptions o;
  CLI::App app{"Score the alignment on a capture with ground truth: from the true poses perturbed to an RMS "
               "reprojection error of the mesh vertices in each band, align and report per band and mode the "
               "success rate (final RMS < 1 px), the median final error and the seconds per frame.",
               "etex eval-align"};
  app.add_option("dataset", dir, "a capture with ground_truth/ (a simulated rig's, or an imported data set's)")->required();
  app.add_option("--trials", o.trials, "per band and mode: frames (frame mode) or rig runs (rig mode)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  CLI::Option* modes_opt = app.add_option("--modes", modes, "modes to score (default frame,rig; frame alone on a "
                                                            "capture without a rig calibration)")
                               ->check(CLI::IsMember({"frame", "rig"}))
                               ->delimiter(',');
  app.add_option("--views", o.seqs, "only these colour frames (seqs, comma-separated)")->delimiter(',');
  app.add_flag("--good-views", o.good_views_only,
               "only the views the data set marks as clean silhouettes (an imported Middlebury capture)");
  app.add_option("--mesh", o.mesh, "model to align to (default: the capture's ground_truth/mesh.ply)");
  app.add_option("--rig-frames", o.rig_frames, "frames per rig run, spread over the capture (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--eval-seed", o.seed, "seed of the perturbations")->capture_default_str();
  std::vector<std::string> bands;
  app.add_option("--bands", bands, "start RMS bands LO-HI (pixels), default 10-30,30-60")->delimiter(',');
  app.add_flag("--json", json, "print the result as JSON");
  AddAlignCliOptions(app, o.align, mode_unused, estimator);
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  FinishAlignCliOptions(o.align, mode_unused, estimator);
  o.modes.clear();
  for (const std::string& m : modes) {
    AlignMode am;
    ParseAlignMode(m, am);
    o.modes.push_back(am);
  }
  if (!bands.empty()) o.bands.clear();
  for (const std::string& b : bands) {
    double lo = 0, hi = 0;
    if (std::sscanf(b.c_str(), "%lf-%lf", &lo, &hi) != 2) {
      std::fprintf(stderr, "etex eval-align: --bands: expected LO-HI, got '%s'\n", b.c_str());
      return kExitUsage;
    }
    o.bands.emplace_back(lo, hi);
  }
  Dataset ds;
  if (Status s = OpenDataset(dir, ds, false); !s.ok()) {
    std::fprintf(stderr, "etex eval-align: %s\n", s.message().c_str());
    return kExitUsage;
  }
  // An imported capture's truth is its own per-view calibration: no rig to score by default.
  const bool rig_calibration = HasRigCalibration(ds);
  if (!rig_calibration && modes_opt->count() == 0) o.modes = {AlignMode::kFrame};
  ThrowIfError(o.Check());
  const nlohmann::json r = EvaluateAlignment(ds, o);
  if (json) {
    std::printf("%s\n", r.dump(2).c_str());
    return kExitOk;
  }
  std::printf("estimator %s, %d trials per band and mode, success = final RMS < %.2f px\n",
              r["estimator"].get<std::string>().c_str(), o.trials, o.success_px);
  if (!rig_calibration)
    std::printf("no rig calibration: truth = %s (per-view cameras), frame mode only, %zu views\n",
                r["truth"].get<std::string>().c_str(), r["views"].size());
  for (const nlohmann::json& b : r["results"])
    std::printf("  %-5s %3.0f-%-3.0f px: success %.3f  median final %.3f px  p90 %.3f px  %.2f s/frame (%d frames)\n",
                b["mode"].get<std::string>().c_str(), b["band_px"][0].get<double>(), b["band_px"][1].get<double>(),
                b["success_rate"].get<double>(), b["median_final_px"].get<double>(), b["p90_final_px"].get<double>(),
                b["seconds_per_frame"].get<double>(), b["frames"].get<int>());
  return kExitOk;
}

}  // namespace er
