#include "host/calibrate/photometry_truth.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/json_reader.h"
#include "common/rig_config.h"

namespace er {

nlohmann::json ComparePhotometry(const nlohmann::json& rig_config, const Intrinsics& k, const Photometry& fit) {
  if (!rig_config.contains("sim")) return nullptr;
  SimConfig::CameraPhotometry truth;
  if (rig_config["sim"].contains("photometry")) {
    Problems problems;
    JsonReader r(rig_config["sim"]["photometry"], "$.sim.photometry", problems);
    ReadSimPhotometry(r, truth);
    if (!problems.empty()) return nullptr;
  }
  Photometry true_flat;  // the truth's vignetting in the fitted model's terms
  true_flat.width = k.width;
  true_flat.height = k.height;
  true_flat.vignetting_centre_px = {k.cx, k.cy};
  true_flat.vignetting = {truth.vignetting[0], truth.vignetting[1], truth.vignetting[2]};
  const double g = truth.colour_gains[1];
  const double wb_true[3] = {truth.colour_gains[0] / g, 1.0, truth.colour_gains[2] / g};
  std::vector<double> rel;
  for (int gy = 0; gy <= 24; ++gy)
    for (int gx = 0; gx <= 32; ++gx) {
      const double x = k.width * gx / 32.0, y = k.height * gy / 24.0;
      for (int c = 0; c < 3; ++c)
        rel.push_back(std::abs(fit.Vignetting(x, y) * fit.white_balance[c] / (true_flat.Vignetting(x, y) * wb_true[c]) - 1));
    }
  std::sort(rel.begin(), rel.end());
  double response_rel = 0, response_abs = 0;
  for (double x = 0.01; x <= 1.0 + 1e-9; x *= 1.05) {
    const double est = fit.InverseResponse(255.0 * truth.Encode(x));
    response_rel = std::max(response_rel, std::abs(est / x - 1));
    response_abs = std::max(response_abs, std::abs(est - x));
  }
  return {{"flat_field_max_rel", rel.back()},
          {"flat_field_p95_rel", rel[rel.size() * 95 / 100]},
          {"white_balance_rel",
           {fit.white_balance[0] / wb_true[0] - 1, fit.white_balance[1] - 1, fit.white_balance[2] / wb_true[2] - 1}},
          {"vignetting_centre_px", {fit.vignetting_centre_px[0] - k.cx, fit.vignetting_centre_px[1] - k.cy}},
          {"response_max_rel", response_rel},
          {"response_max_abs", response_abs}};
}

}  // namespace er
