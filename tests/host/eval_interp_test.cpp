// Held-out interpolation (host/synth/eval_interp.h) on a small simulated capture: 24 frames 15
// degrees apart, every 4th compressed, the rest synthesised from interpolated coefficients and
// compared with the real images, beside the image-based baselines.
#include <gtest/gtest.h>

#include <cmath>

#include "host/eigen/model_file.h"
#include "host/synth/eval_interp.h"
#include "host/synth/image_error.h"
#include "host/synth/view_reproject.h"
#include "tests/cells/sim_capture.h"

namespace er {
namespace {

EvalInterpOptions Options(const std::string& dir) {
  EvalInterpOptions o;
  o.train_step_deg = 60;
  o.test_step_deg = 15;
  o.compress.out = dir + "/train.etex";
  o.compress.cells.progress_every = 0;
  o.compress.compress.threads = o.compress.cells.threads = o.threads = 2;
  return o;
}

TEST(EvalInterp, SplitsEveryFourthFrameForTraining) {
  const test::SimCapture& c = test::SmallSimCapture(24, 15.0);
  std::vector<std::size_t> train, test;
  SplitFrames(c.frames, Options("/tmp"), train, test);
  ASSERT_EQ(train.size(), 6u);
  EXPECT_EQ(test.size(), 18u);
  for (std::size_t t : train) EXPECT_EQ(std::fmod(c.frames[t].table_angle_deg, 60.0), 0.0);
  EvalInterpOptions o = Options("/tmp");
  o.test_step_deg = 30;  // every other frame tested, every fourth trained
  SplitFrames(c.frames, o, train, test);
  EXPECT_EQ(train.size(), 6u);
  EXPECT_EQ(test.size(), 6u);
  for (std::size_t t : test) EXPECT_EQ(std::fmod(c.frames[t].table_angle_deg, 60.0), 30.0);
}

TEST(EvalInterp, Refusals) {
  const test::SimCapture& c = test::SmallSimCapture(24, 15.0);
  std::vector<std::size_t> train, test;
  EvalInterpOptions o = Options("/tmp");
  o.train_step_deg = 50;  // not a multiple of 15
  EXPECT_FALSE(o.Check().ok());
  o.train_step_deg = 15;  // the same step: nothing held out
  EXPECT_FALSE(o.Check().ok());
  o = Options("/tmp");
  o.test_step_deg = 10, o.train_step_deg = 40;  // 10 deg is not a multiple of the 15 deg capture step
  EXPECT_THROW(SplitFrames(c.frames, o, train, test), Error);
  o.test_step_deg = 0;
  EXPECT_FALSE(o.Check().ok());
  o = Options("/tmp");
  o.train_step_deg = 360, o.test_step_deg = 15;  // one training frame only
  EXPECT_THROW(SplitFrames(c.frames, o, train, test), Error);
}

TEST(EvalInterp, InterpolationGivesFinitePsnrAndBeatsAWrongBaseline) {
  const test::SimCapture& c = test::SmallSimCapture(24, 15.0);
  test::TempFolder tmp;
  const std::string mesh = tmp.path() + "/mesh.ply";
  ASSERT_TRUE(WriteMeshPly(mesh, c.scene->Mesh()).ok());
  const EvalInterpOptions o = Options(tmp.path());
  const nlohmann::json j = RunEvalInterp(c.scene->Mesh(), mesh, c.frames, [&](std::size_t i) { return c.images[i]; }, o);
  std::printf("%s\n", j.dump().c_str());
  for (const char* k : {"psnr_interp_db", "psnr_nearest_db", "psnr_crossfade_db", "error_per_pixel_interp",
                        "error_per_pixel_nearest", "error_per_pixel_crossfade", "seconds"}) {
    ASSERT_TRUE(j.contains(k) && j[k].is_number()) << k;
    EXPECT_TRUE(std::isfinite(j[k].get<double>())) << k;
  }
  EXPECT_EQ(j["frames"].get<int>(), 18);
  EXPECT_EQ(j["train_frames"].get<int>(), 6);
  EXPECT_GT(j["psnr_interp_db"].get<double>(), 15.0);
  EXPECT_GT(j["psnr_nearest_db"].get<double>(), 15.0);

  // A deliberately wrong baseline: each held-out frame textured from the training view farthest
  // from it in angle (no fallback), which sees the other side of the object.
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(c.scene->Mesh(), caster).ok());
  ErrorStats wrong, interp_again;
  std::vector<std::size_t> train, test;
  SplitFrames(c.frames, o, train, test);
  for (std::size_t h : test) {
    std::size_t far = train[0];
    double best = -1;
    for (std::size_t t : train) {
      const double d = std::abs(DeltaDeg(c.frames[h].table_angle_deg, c.frames[t].table_angle_deg));
      if (d > best) best = d, far = t;
    }
    const SourceView v{&c.images[far], c.frames[far].cam_from_world, c.frames[far].intrinsics, 1.0};
    wrong.Add(CompareImages(c.images[h], ReprojectViews(c.scene->Mesh(), *caster, c.frames[h].cam_from_world,
                                                        c.frames[h].intrinsics, {v}, ReprojectOptions{1, 2})));
  }
  std::printf("wrong baseline: PSNR %.2f dB, error per pixel %.3f\n", wrong.PsnrDb(), wrong.ErrorPerPixel());
  EXPECT_GT(j["psnr_interp_db"].get<double>(), wrong.PsnrDb() + 3.0);
  EXPECT_LT(j["error_per_pixel_interp"].get<double>(), wrong.ErrorPerPixel());
}

// The held-out run with chart cells (`etex eval-interp --cell-size chart`): its synthesis regrows
// the training model's charts, so the held-out frames come out as well as with triangle cells.
TEST(EvalInterp, ChartCellsInterpolateAsWellAsTriangleCells) {
  const test::SimCapture& c = test::SmallSimCapture(24, 15.0);
  test::TempFolder tmp;
  const std::string mesh = tmp.path() + "/mesh.ply";
  ASSERT_TRUE(WriteMeshPly(mesh, c.scene->Mesh()).ok());
  const EvalInterpOptions tri = Options(tmp.path());
  EvalInterpOptions chart = Options(tmp.path());
  chart.compress.cells.cell_size = CellSizeMode::kChart;
  chart.compress.cells.texel_px = ChartOptions{}.texel_px;
  chart.compress.cells.min_visible = 0.1;
  ASSERT_TRUE(chart.Check().ok());
  const auto load = [&](std::size_t i) { return c.images[i]; };
  const nlohmann::json jt = RunEvalInterp(c.scene->Mesh(), mesh, c.frames, load, tri);
  const nlohmann::json jc = RunEvalInterp(c.scene->Mesh(), mesh, c.frames, load, chart);
  std::printf("held out: triangle cells %.2f dB, chart cells %.2f dB, nearest view %.2f dB\n",
              jt["psnr_interp_db"].get<double>(), jc["psnr_interp_db"].get<double>(),
              jc["psnr_nearest_db"].get<double>());
  EXPECT_EQ(jc["frames"].get<int>(), 18);
  const Model m = ReadModel(chart.compress.out);
  EXPECT_EQ(m.meta.value("cell_size", nlohmann::json()).value("mode", ""), "chart");
  EXPECT_GT(jc["psnr_interp_db"].get<double>(), jt["psnr_interp_db"].get<double>() - 1.0);
  EXPECT_EQ(jc["psnr_nearest_db"].get<double>(), jt["psnr_nearest_db"].get<double>())
      << "the baselines do not depend on the cells";
}

// The re-projection itself: a view re-projected from its own image gives that image back on the
// object (up to resampling and silhouettes).
TEST(EvalInterp, ReprojectingAViewOntoItselfReproducesIt) {
  const test::SimCapture& c = test::SmallSimCapture(24, 15.0);
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(c.scene->Mesh(), caster).ok());
  const CellFrame& f = c.frames[5];
  const SourceView v{&c.images[5], f.cam_from_world, f.intrinsics, 1.0};
  const ErrorStats e =
      CompareImages(c.images[5], ReprojectViews(c.scene->Mesh(), *caster, f.cam_from_world, f.intrinsics, {v}));
  const double interior = ErrorStats::Per(e.abs_sum - e.silhouette_abs, e.pixels - e.silhouette);
  EXPECT_GT(e.pixels, 2000u);
  EXPECT_LT(interior, 1.5);
}

}  // namespace
}  // namespace er
