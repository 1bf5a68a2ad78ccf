// etex report DATASET [--model M] [--out DIR]: the HTML report of a compressed capture (Table 1
// row beside the paper's, Figures 4 and 6, input vs synthesised frames, k per cell).
#include <cstdio>

#include "host/exe/commands.h"
#include "host/report/report_job.h"

namespace er {

int RunReport(int argc, char** argv) {
  ReportOptions o;
  std::string log_level = "info";
  bool no_spectrum = false, json = false;
  CLI::App app{"Write DIR/index.html with PNG/SVG pictures: this capture's Table 1 row beside the paper's "
               "cat and raccoon, Figure 4 (eigen ratio and error against dimensions), Figure 6 (a cell's G "
               "in three dimensions, captured and interpolated poses), input vs synthesised frames with "
               "error maps, and the histogram of k with the highest-k cells shown on the object.",
               "etex report"};
  app.add_option("dataset", o.dataset, "the capture folder")->required();
  app.add_option("--model", o.model, "the model (default DATASET/etex/model.etex; MODEL.json must be beside it)");
  app.add_option("--out", o.out, "output folder (default DATASET/etex/report)");
  app.add_option("--mesh", o.mesh, "the mesh (default: the path recorded in the model)");
  app.add_option("--frames", o.frames, "input/synthesised/error triples shown")->capture_default_str();
  app.add_option("--max-dims", o.max_dims, "Figure 4's largest number of dimensions")->capture_default_str();
  app.add_option("--interp-step", o.interp_step_deg, "Figure 6: degrees between interpolated poses")
      ->capture_default_str();
  app.add_option("--top-fraction", o.top_fraction, "share of cells (largest k) shown on the object")
      ->capture_default_str();
  app.add_flag("--no-spectrum", no_spectrum,
               "when MODEL.json has no spectrum, do not rebuild the cells for Figure 4 (the page says so)");
  app.add_option("--threads", o.threads, "worker threads (0: all cores)")->capture_default_str();
  app.add_flag("--json", json, "print the summary as one JSON object");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  o.recompute_spectrum = !no_spectrum;
  const nlohmann::json s = RunReport(o);
  if (json) {
    std::printf("%s\n", s.dump().c_str());
  } else {
    std::printf("%s\n", s["page"].get<std::string>().c_str());
  }
  return kExitOk;
}

}  // namespace er
