// etex synth MODEL (--frame N | --angle DEG) --out IMG.png [--background black|transparent]
#include <cstdio>

#include "common/log.h"
#include "host/exe/commands.h"
#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"

namespace er {

int RunSynth(int argc, char** argv) {
  std::string model_path, out, mesh_path, background = "black", log_level = "warn";
  int frame = -1;
  double angle = 0;
  int threads = 0;
  CLI::App app{"Render the model's mesh at a captured pose with every cell's synthesised texture "
               "(R = G_m V^T + mean).",
               "etex synth"};
  app.add_option("model", model_path, "the model file (etex compress --out)")->required();
  auto* f = app.add_option("--frame", frame, "captured pose index (0-based, in the model's pose table)");
  auto* a = app.add_option("--angle", angle, "table angle (degrees): the nearest captured pose for now");
  f->excludes(a);
  app.add_option("--out", out, "PNG to write")->required();
  app.add_option("--background", background, "black | transparent (RGBA PNG)")
      ->check(CLI::IsMember({"black", "transparent"}))->capture_default_str();
  app.add_option("--mesh", mesh_path, "the mesh (default: the path recorded in the model)");
  app.add_option("--threads", threads, "worker threads (0: all cores)");
  AddLogLevel(app, log_level);
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  if (!ApplyLogLevel(log_level)) return kExitUsage;
  if (frame < 0 && a->count() == 0) {
    std::fprintf(stderr, "etex synth: give --frame N or --angle DEG\n");
    return kExitUsage;
  }
  std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(model_path), mesh_path);
  std::size_t pose = 0;
  if (frame >= 0) {
    if (static_cast<std::size_t>(frame) >= m->meta.poses.size()) {
      std::fprintf(stderr, "etex synth: --frame %d: the model has %zu poses\n", frame, m->meta.poses.size());
      return kExitUsage;
    }
    pose = static_cast<std::size_t>(frame);
  } else {
    pose = m->NearestPose(angle);
    Log("synth")->info("angle {}: nearest captured pose {} at {} deg", angle, pose,
                       m->meta.poses[pose].table_angle_deg);
  }
  const CellFrame& p = m->meta.poses[pose];
  const SynthImage s = RenderView(*m, p.cam_from_world, p.intrinsics, CapturedPoseCoefficients(pose), RenderOptions{2, threads});
  ThrowIfError(background == "transparent" ? WritePngRgba(out, s.rgb, s.alpha) : WritePng(out, s.rgb));
  std::printf("%s: pose %zu (seq %llu, %.2f deg)\n", out.c_str(), pose,
              static_cast<unsigned long long>(p.seq), p.table_angle_deg);
  return kExitOk;
}

}  // namespace er
