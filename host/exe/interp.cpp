// etex interp MODEL --step DEG --out DIR [--method linear|cubic] [--light ID] [--from DEG --to DEG]
// Renders the model every --step degrees of table angle, each cell's coefficients interpolated
// in its eigenspace, into DIR/interp_<angle*1000 as %06d>.png, and writes DIR/index.json.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/log.h"
#include "host/exe/commands.h"
#include "host/exe/render_cli.h"
#include "host/synth/interp.h"
#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"

namespace er {

int RunInterp(int argc, char** argv) {
  std::string model_path, out_dir, method_name = "cubic", log_level = "warn";
  RenderCli render;
  double step = 0, from = 0, to = 360;
  int light = -1;
  InterpOptions io;
  CLI::App app{"Render the model at every --step degrees of table angle: each cell's coefficient rows G "
               "interpolated as a function of the angle, then synthesised (R = g V^T + mean). A captured "
               "angle gives exactly the captured pose's synthesis.",
               "etex interp"};
  app.add_option("model", model_path, "the model file (etex compress --out)")->required();
  app.add_option("--step", step, "degrees between rendered angles")->required();
  app.add_option("--out", out_dir, "folder for interp_NNNNNN.png (angle x 1000) and index.json")->required();
  app.add_option("--method", method_name, "linear | cubic (Catmull-Rom)")->capture_default_str();
  app.add_option("--light", light, "light whose cells are drawn (default: the model's first)");
  app.add_option("--from", from, "first angle (degrees)")->capture_default_str();
  app.add_option("--to", to, "last angle (degrees; a full turn stops one step before from + 360)")
      ->capture_default_str();
  app.add_option("--max-gap", io.max_gap_deg,
                 "a cell not seen over a wider span of angle is drawn from its nearest pose (0: 2.5 x the capture's step)")
      ->capture_default_str();
  render.Add(app);
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  if (!std::isfinite(step) || step < 0.001) {
    std::fprintf(stderr, "etex interp: --step must be a number >= 0.001 degrees, got %g\n", step);
    return kExitUsage;
  }
  if (!std::isfinite(from) || !std::isfinite(to) || to < from) {
    std::fprintf(stderr, "etex interp: --from and --to must be finite with --to >= --from\n");
    return kExitUsage;
  }
  io.method = ParseInterpMethod(method_name);
  ThrowIfError(io.Check());

  // Angles: from, from + step, ... up to `to`, never a full turn twice (names would collide).
  std::vector<double> angles;
  const bool full_turn = to - from >= 360.0 - 1e-9;
  for (long i = 0;; ++i) {
    const double a = from + static_cast<double>(i) * step;
    if (full_turn ? a >= from + 360.0 - 1e-9 : a > to + 1e-9) break;
    angles.push_back(a);
    if (angles.size() > 1000000) {
      std::fprintf(stderr, "etex interp: more than a million frames; use a larger --step\n");
      return kExitUsage;
    }
  }

  std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(model_path), render.mesh_path);
  const int light_id = light >= 0 ? light : m->lights().front();
  m->LightIndex(light_id);  // refuses a light the model does not hold
  std::filesystem::create_directories(out_dir);
  nlohmann::json frames = nlohmann::json::array();
  const auto t0 = std::chrono::steady_clock::now();
  const bool tty = isatty(fileno(stderr)) != 0;
  double max_gap = 0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double a = angles[i];
    const InterpolatedCoefficients g(*m, a, io, light_id);
    max_gap = g.max_gap_deg();
    const Pose3 cam_from_world = CamFromWorldAtAngle(*m, a, light_id);
    const SynthImage s = RenderView(*m, cam_from_world, IntrinsicsAtAngle(*m, a, light_id), g,
                                    RenderOptions{2, render.threads, light_id});
    const double wrapped = WrapDeg(a);
    char name[40];
    std::snprintf(name, sizeof name, "interp_%06ld.png", std::lround(wrapped * 1000.0) % 360000);
    const std::string path = out_dir + "/" + name;
    ThrowIfError(render.Write(path, s));
    const std::size_t pose = CapturedPoseAt(*m, a, light_id, io.same_angle_deg);
    std::uint64_t stand_in = 0;
    for (std::uint8_t src : s.source) stand_in += src == kPixelApproxRow || src == kPixelNoCell;
    frames.push_back({{"angle_deg", wrapped}, {"file", name}, {"captured", pose != SIZE_MAX},
                      {"pose", pose != SIZE_MAX ? nlohmann::json(pose) : nlohmann::json(nullptr)},
                      {"stand_in_pixels", stand_in}});
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Every frame on a terminal (one line, overwritten); in a log, every tenth of the run.
    const bool last = i + 1 == angles.size();
    if (tty || last || (i + 1) % std::max<std::size_t>(1, angles.size() / 10) == 0)
      std::fprintf(stderr, "%setex interp: %zu/%zu  %.3f deg%s  %.2f s/frame%s", tty ? "\r" : "", i + 1,
                   angles.size(), wrapped, pose != SIZE_MAX ? " (captured)" : tty ? "           " : "",
                   secs / static_cast<double>(i + 1), tty && !last ? "" : "\n");
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const nlohmann::json index = {{"model", model_path},
                                {"method", InterpMethodName(io.method)},
                                {"light_id", light_id},
                                {"step_deg", step},
                                {"from_deg", from},
                                {"to_deg", to},
                                {"max_gap_deg", max_gap},
                                {"camera", "cam_from_table interpolated between the bracketing poses"},
                                {"seconds", seconds},
                                {"seconds_per_frame", angles.empty() ? 0.0 : seconds / static_cast<double>(angles.size())},
                                {"frames", frames}};
  ThrowIfError(WriteFileAtomic(out_dir + "/index.json", index.dump(2)));
  std::printf("%s: %zu frames (%s, light %d), %.2f s per frame\n", out_dir.c_str(), angles.size(),
              InterpMethodName(io.method), light_id, angles.empty() ? 0.0 : seconds / static_cast<double>(angles.size()));
  return kExitOk;
}

}  // namespace er
