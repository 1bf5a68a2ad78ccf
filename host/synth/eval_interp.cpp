#include "host/synth/eval_interp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "common/log.h"
#include "host/synth/image_error.h"
#include "host/synth/view_reproject.h"

namespace er {
namespace {

double CaptureStep(const std::vector<CellFrame>& frames) {
  std::vector<double> gaps;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const double g = std::abs(DeltaDeg(frames[i - 1].table_angle_deg, frames[i].table_angle_deg));
    if (g > 1e-6) gaps.push_back(g);
  }
  if (gaps.empty()) return 0;
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  return gaps[gaps.size() / 2];
}

nlohmann::json Scores(const ErrorStats& e) {
  return {{"psnr_db", e.PsnrDb()}, {"error_per_pixel", e.ErrorPerPixel()},
          {"error_per_pixel_interior", ErrorStats::Per(e.abs_sum - e.silhouette_abs, e.pixels - e.silhouette)}};
}

}  // namespace

Status EvalInterpOptions::Check() const {
  if (!(train_step_deg > 0) || !(test_step_deg > 0) || !std::isfinite(train_step_deg) || !std::isfinite(test_step_deg))
    return {Code::kInvalidArgument, "--train-step and --test-step must be positive"};
  const double ratio = train_step_deg / test_step_deg;
  if (std::abs(ratio - std::round(ratio)) > 1e-6 || std::round(ratio) < 2)
    return {Code::kInvalidArgument, "--train-step must be a multiple (>= 2x) of --test-step"};
  if (background_level < 0 || background_level > 254)
    return {Code::kInvalidArgument, "background_level must be in [0, 254]"};
  if (threads < 0) return {Code::kInvalidArgument, "threads must be >= 0"};
  return compress.Check();
}

void SplitFrames(const std::vector<CellFrame>& frames, const EvalInterpOptions& options,
                 std::vector<std::size_t>& train, std::vector<std::size_t>& test) {
  ThrowIfError(options.Check());
  train.clear();
  test.clear();
  const double step = CaptureStep(frames);
  if (step <= 0) throw Error("eval-interp: the frames have fewer than two table angles", Code::kInvalidArgument);
  const double per_test = options.test_step_deg / step;
  const long stride = std::lround(per_test);
  if (stride < 1 || std::abs(per_test - static_cast<double>(stride)) > 0.05)
    throw Error("eval-interp: --test-step " + std::to_string(options.test_step_deg) +
                    " deg is not a multiple of the capture's angle step " + std::to_string(step) + " deg",
                Code::kInvalidArgument);
  const long train_stride = stride * std::lround(options.train_step_deg / options.test_step_deg);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i % static_cast<std::size_t>(train_stride) == 0)
      train.push_back(i);
    else if (i % static_cast<std::size_t>(stride) == 0)
      test.push_back(i);
  }
  if (train.size() < 2 || test.empty())
    throw Error("eval-interp: " + std::to_string(frames.size()) + " frames give " + std::to_string(train.size()) +
                    " training and " + std::to_string(test.size()) + " held-out frames (need >= 2 and >= 1)",
                Code::kInvalidArgument);
}

nlohmann::json RunEvalInterp(const TriMesh& mesh, const std::string& mesh_path,
                             const std::vector<CellFrame>& frames, const FrameLoader& load,
                             const EvalInterpOptions& options) {
  ThrowIfError(options.Check());
  const auto t0 = std::chrono::steady_clock::now();
  auto log = Log("eval-interp");
  std::vector<std::size_t> train, test;
  SplitFrames(frames, options, train, test);
  log->info("{} training frames, {} held out", train.size(), test.size());

  std::vector<CellFrame> train_frames;
  for (std::size_t i : train) train_frames.push_back(frames[i]);
  CompressJobOptions co = options.compress;
  co.evaluate = false;
  const nlohmann::json cj = RunCompressJob(mesh, mesh_path, train_frames, [&](std::size_t i) { return load(train[i]); }, co);
  std::unique_ptr<SynthModel> sm = SynthModel::Open(ReadModel(co.out), mesh);

  std::vector<RgbImage> train_images;
  for (std::size_t i : train) train_images.push_back(load(i));

  ErrorStats interp, nearest, cross;
  nlohmann::json per_frame = nlohmann::json::array();
  for (std::size_t h : test) {
    const CellFrame& f = frames[h];
    const RgbImage real = load(h);
    const SynthImage si = RenderView(*sm, f.cam_from_world, f.intrinsics,
                                     InterpolatedCoefficients(*sm, f.table_angle_deg, options.method),
                                     RenderOptions{2, options.threads});
    // Training views by angular distance.
    std::vector<std::size_t> order(train.size());
    std::iota(order.begin(), order.end(), 0);
    auto dist = [&](std::size_t t) { return std::abs(DeltaDeg(f.table_angle_deg, train_frames[t].table_angle_deg)); };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return dist(a) < dist(b); });
    std::vector<SourceView> views;
    for (std::size_t t : order) views.push_back({&train_images[t], train_frames[t].cam_from_world, train_frames[t].intrinsics, 1.0});
    const SynthImage sn = ReprojectViews(mesh, *sm->caster, f.cam_from_world, f.intrinsics, views,
                                         ReprojectOptions{1, options.threads});
    // Cross-fade: linear in angle between the two nearest (the nearer weighs more).
    const double d0 = dist(order[0]), d1 = dist(order[1]);
    views[0].weight = d0 + d1 > 0 ? d1 / (d0 + d1) : 0.5;
    views[1].weight = d0 + d1 > 0 ? d0 / (d0 + d1) : 0.5;
    const SynthImage sc = ReprojectViews(mesh, *sm->caster, f.cam_from_world, f.intrinsics, views,
                                         ReprojectOptions{2, options.threads});
    const ErrorStats ei = CompareImages(real, si, options.background_level);
    const ErrorStats en = CompareImages(real, sn, options.background_level);
    const ErrorStats ec = CompareImages(real, sc, options.background_level);
    interp.Add(ei), nearest.Add(en), cross.Add(ec);
    per_frame.push_back({{"seq", f.seq}, {"table_angle_deg", f.table_angle_deg},
                         {"psnr_interp_db", ei.PsnrDb()}, {"psnr_nearest_db", en.PsnrDb()},
                         {"psnr_crossfade_db", ec.PsnrDb()}});
    log->info("{:.1f} deg: interp {:.2f} dB, nearest {:.2f} dB, cross-fade {:.2f} dB", f.table_angle_deg,
              ei.PsnrDb(), en.PsnrDb(), ec.PsnrDb());
  }
  nlohmann::json j;
  j["psnr_interp_db"] = interp.PsnrDb();
  j["psnr_nearest_db"] = nearest.PsnrDb();
  j["psnr_crossfade_db"] = cross.PsnrDb();
  j["error_per_pixel_interp"] = interp.ErrorPerPixel();
  j["error_per_pixel_nearest"] = nearest.ErrorPerPixel();
  j["error_per_pixel_crossfade"] = cross.ErrorPerPixel();
  j["error_per_pixel_interior_interp"] = Scores(interp)["error_per_pixel_interior"];
  j["error_per_pixel_interior_nearest"] = Scores(nearest)["error_per_pixel_interior"];
  j["error_per_pixel_interior_crossfade"] = Scores(cross)["error_per_pixel_interior"];
  j["margin_db"] = interp.PsnrDb() - nearest.PsnrDb();
  j["frames"] = test.size();
  j["train_frames"] = train.size();
  j["train_step_deg"] = options.train_step_deg;
  j["test_step_deg"] = options.test_step_deg;
  j["method"] = InterpMethodName(options.method);
  j["object_pixels"] = interp.pixels;
  j["model"] = co.out;
  j["model_bytes"] = cj.value("model_bytes", 0.0);
  j["avg_dims"] = cj.value("avg_dims", 0.0);
  j["compression_ratio"] = cj.value("compression_ratio", 0.0);
  j["per_frame"] = per_frame;
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return j;
}

}  // namespace er
