// etex synth MODEL (--frame N | --angle DEG) --out IMG.png [--method linear|cubic]
//   [--lights 0,1 [--weights 1,0.5] [--sum linear|values]] [--background black|transparent]
#include <cmath>
#include <cstdio>
#include <memory>

#include "common/log.h"
#include "host/exe/commands.h"
#include "host/exe/render_cli.h"
#include "host/synth/interp.h"
#include "host/synth/light_sum.h"
#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"

namespace er {

int RunSynth(int argc, char** argv) {
  std::string model_path, out, log_level = "warn", method_name = "cubic", sum_name = "linear";
  RenderCli render;
  int frame = -1;
  double angle = 0;
  std::vector<int> lights;
  std::vector<double> weights;
  CLI::App app{"Render the model's mesh with every cell's synthesised texture (R = g V^T + mean): at a "
               "captured pose (--frame), or at any table angle (--angle) with g interpolated in each "
               "cell's eigenspace; under one light or a weighted sum of lights (--lights, --weights).",
               "etex synth"};
  app.add_option("model", model_path, "the model file (etex compress --out)")->required();
  auto* f = app.add_option("--frame", frame, "captured pose index (0-based, in the model's pose table)");
  auto* a = app.add_option("--angle", angle, "table angle (degrees); between captured poses G is interpolated");
  f->excludes(a);
  app.add_option("--method", method_name, "interpolation for --angle: linear | cubic")->capture_default_str();
  app.add_option("--lights", lights, "light ids to sum, e.g. 0,1 (default: the frame's light, or the model's first)")
      ->delimiter(',');
  app.add_option("--weights", weights, "one weight per --lights entry (default: all 1)")->delimiter(',');
  app.add_option("--sum", sum_name, "where the lights are summed: linear (light) | values (0..255 codes)")
      ->capture_default_str();
  app.add_option("--out", out, "PNG to write")->required();
  render.Add(app);
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  if (f->count() == 0 && a->count() == 0) {
    std::fprintf(stderr, "etex synth: give --frame N or --angle DEG\n");
    return kExitUsage;
  }
  if (f->count() > 0 && frame < 0) {
    std::fprintf(stderr, "etex synth: --frame must be >= 0\n");
    return kExitUsage;
  }
  if (a->count() > 0 && !std::isfinite(angle)) {
    std::fprintf(stderr, "etex synth: --angle must be a finite number of degrees\n");
    return kExitUsage;
  }
  if (!weights.empty() && weights.size() != lights.size()) {
    std::fprintf(stderr, "etex synth: %zu --weights for %zu --lights\n", weights.size(), lights.size());
    return kExitUsage;
  }
  for (double w : weights)
    if (!std::isfinite(w)) {
      std::fprintf(stderr, "etex synth: --weights must be finite numbers\n");
      return kExitUsage;
    }
  for (int l : lights)
    if (l < 0) {
      std::fprintf(stderr, "etex synth: --lights: light ids are >= 0, got %d\n", l);
      return kExitUsage;
    }
  const InterpMethod method = ParseInterpMethod(method_name);
  const LightSumSpace space = ParseLightSumSpace(sum_name);

  std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(model_path), render.mesh_path);
  for (int l : lights) m->LightIndex(l);  // refuses a light the model does not hold
  Pose3 cam_from_world;
  Intrinsics K;
  double deg = angle;
  int frame_light = -1;
  if (f->count() > 0) {
    if (static_cast<std::size_t>(frame) >= m->meta.poses.size()) {
      std::fprintf(stderr, "etex synth: --frame %d: the model has %zu poses\n", frame, m->meta.poses.size());
      return kExitUsage;
    }
    const CellFrame& p = m->meta.poses[static_cast<std::size_t>(frame)];
    cam_from_world = p.cam_from_world;
    K = p.intrinsics;
    deg = p.table_angle_deg;
    frame_light = p.light_id;
  } else {
    const int cam_light = lights.empty() ? m->lights().front() : lights.front();
    cam_from_world = CamFromWorldAtAngle(*m, angle, cam_light);
    K = IntrinsicsAtAngle(*m, angle, cam_light);
  }

  SynthImage s;
  if (lights.empty()) {
    const int light = f->count() > 0 ? frame_light : m->lights().front();
    const RenderOptions ro{2, render.threads, light};
    if (f->count() > 0)
      s = RenderView(*m, cam_from_world, K, CapturedPoseCoefficients(static_cast<std::size_t>(frame)), ro);
    else
      s = RenderView(*m, cam_from_world, K, InterpolatedCoefficients(*m, angle, method, light), ro);
    lights = {light};
    weights = {1.0};
  } else {
    if (weights.empty()) weights.assign(lights.size(), 1.0);
    // At a frame's angle each light's cells give their own captured row there (exact match).
    std::vector<std::unique_ptr<InterpolatedCoefficients>> own;
    std::vector<const CoefficientSource*> sources;
    for (int l : lights) {
      own.push_back(std::make_unique<InterpolatedCoefficients>(*m, deg, method, l));
      sources.push_back(own.back().get());
    }
    s = RenderLightSum(*m, cam_from_world, K, lights, weights, sources, space, RenderOptions{2, render.threads, -1});
  }
  ThrowIfError(render.Write(out, s));
  const std::size_t captured = CapturedPoseAt(*m, deg, lights.front());
  std::string what;
  for (std::size_t i = 0; i < lights.size(); ++i)
    what += (i ? " + " : "") + std::to_string(weights[i]).substr(0, 5) + " x light " + std::to_string(lights[i]);
  std::printf("%s: %.3f deg (%s), %s\n", out.c_str(), WrapDeg(deg),
              captured != SIZE_MAX ? ("captured pose " + std::to_string(captured)).c_str()
                                   : (std::string("interpolated, ") + InterpMethodName(method)).c_str(),
              what.c_str());
  return kExitOk;
}

}  // namespace er
