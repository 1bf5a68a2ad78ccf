// Eigenspace interpolation (host/synth/interp.h) and multi-light models (per-light cells, light
// summation): on synthetic models with known G curves, and on small simulated captures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/dataset.h"
#include "common/frame_tag.h"
#include "common/poses.h"
#include "host/synth/compress_job.h"
#include "host/synth/image_error.h"
#include "host/synth/interp.h"
#include "host/synth/light_sum.h"
#include "host/synth/render_view.h"
#include "sim_capture.h"

namespace er {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A fixed camera looking at the turntable axis: cam_from_table.
Pose3 CamFromTable() { return LookAt(Vec3(0.0, -1.0, 0.3), Vec3(0, 0, 0.05), Vec3(0, 0, 1)); }

// A two-triangle mesh and a model over `angles` (light by light) whose cells' G columns are
// g_i(a) = 40 sin(a + i) + 5 i; `skip(face, angle)` removes poses from a cell.
struct SyntheticModel {
  std::unique_ptr<SynthModel> m;
};

CellModelMeta MetaFor(const std::vector<double>& angles, const std::vector<int>& lights) {
  CellModelMeta meta;
  meta.mesh_path = "/synthetic";
  meta.faces = 2;
  meta.fixed_side = 2;
  meta.lights = lights;
  std::uint64_t seq = 1;
  for (int l : lights)
    for (double a : angles) {
      CellFrame f;
      f.seq = seq++;
      f.light_id = l;
      f.table_angle_deg = a;
      f.cam_from_world = CamFromTable() * TableFromWorld(a);
      meta.poses.push_back(f);
    }
  return meta;
}

TriMesh TwoTriangles() {
  TriMesh mesh;
  mesh.vertices = {{-0.05f, 0, 0}, {0.05f, 0, 0}, {0, 0, 0.1f}, {0, 0.05f, 0.1f}};
  mesh.faces = {{0, 1, 2}, {1, 3, 2}};
  mesh.ComputeNormals();
  return mesh;
}

float Curve(double angle_deg, int i, int light) {
  return static_cast<float>(40.0 * std::sin(angle_deg * kPi / 180.0 + i) + 5.0 * i + 10.0 * light);
}

template <class Skip>
std::unique_ptr<SynthModel> MakeModel(const std::vector<double>& angles, const std::vector<int>& lights, Skip skip) {
  const CellModelMeta meta = MetaFor(angles, lights);
  Model model;
  model.meta = meta.ToJson();
  model.pose_count = static_cast<std::uint32_t>(meta.poses.size());
  const int k = 3;
  const CellLayout L{2, ChromaLayout::k411};
  for (int l : lights)
    for (std::uint32_t face = 0; face < 2; ++face) {
      ModelCell c;
      c.cell_id = face;
      c.extra = {2};
      for (std::uint32_t p = 0; p < meta.poses.size(); ++p)
        if (meta.poses[p].light_id == l && !skip(face, meta.poses[p].table_angle_deg)) c.poses.push_back(p);
      c.basis.mean.assign(static_cast<std::size_t>(L.dims()), 100.0f);
      c.basis.V = Eigen::MatrixXf::Identity(L.dims(), k);
      c.basis.G.resize(static_cast<Eigen::Index>(c.poses.size()), k);
      for (std::size_t r = 0; r < c.poses.size(); ++r)
        for (int i = 0; i < k; ++i)
          c.basis.G(static_cast<Eigen::Index>(r), i) = Curve(meta.poses[c.poses[r]].table_angle_deg, i, l);
      model.cells.push_back(std::move(c));
    }
  return SynthModel::Open(std::move(model), TwoTriangles());
}

std::vector<double> Angles(double step) {
  std::vector<double> a;
  for (double x = 0; x < 360.0 - 1e-9; x += step) a.push_back(x);
  return a;
}

std::vector<float> RowOf(const SynthModel& m, std::size_t cell, std::size_t r) {
  const Eigen::MatrixXf& G = m.model.cells[cell].basis.G;
  std::vector<float> g(static_cast<std::size_t>(G.cols()));
  for (Eigen::Index i = 0; i < G.cols(); ++i) g[static_cast<std::size_t>(i)] = G(static_cast<Eigen::Index>(r), i);
  return g;
}

TEST(Interp, CapturedAnglesGiveTheStoredRowsBitForBit) {
  auto m = MakeModel(Angles(15), {0}, [](std::uint32_t, double) { return false; });
  for (InterpMethod method : {InterpMethod::kLinear, InterpMethod::kCubic})
    for (std::size_t r = 0; r < m->model.cells[0].poses.size(); ++r) {
      const double a = m->meta.poses[m->model.cells[0].poses[r]].table_angle_deg;
      // Also the same angle a turn away: the curve is periodic.
      for (double shift : {0.0, 360.0, -720.0}) {
        std::vector<float> g;
        bool approx = true;
        ASSERT_TRUE(InterpolatedCoefficients(*m, a + shift, method).Row(*m, 0, g, approx));
        EXPECT_FALSE(approx);
        const std::vector<float> want = RowOf(*m, 0, r);
        ASSERT_EQ(g.size(), want.size());
        EXPECT_EQ(std::memcmp(g.data(), want.data(), g.size() * sizeof(float)), 0) << a << " " << shift;
      }
    }
}

TEST(Interp, LinearMidpointIsTheMeanOfTheNeighbours) {
  auto m = MakeModel(Angles(15), {0}, [](std::uint32_t, double) { return false; });
  for (std::size_t r = 0; r < 24; ++r) {
    const std::size_t r1 = (r + 1) % 24;  // wraps at 345 -> 0
    std::vector<float> g;
    bool approx = true;
    ASSERT_TRUE(InterpolatedCoefficients(*m, 15.0 * r + 7.5, InterpMethod::kLinear).Row(*m, 0, g, approx));
    EXPECT_FALSE(approx);
    const std::vector<float> a = RowOf(*m, 0, r), b = RowOf(*m, 0, r1);
    for (std::size_t i = 0; i < g.size(); ++i)
      EXPECT_FLOAT_EQ(g[i], 0.5f * (a[i] + b[i])) << r << " " << i;
  }
}

// A sinusoidal G sampled every 15 degrees: Catmull-Rom's error is O(h^3) (h = 0.26 rad: ~0.4e-3
// of the amplitude, bound 2e-3 x 40 = 0.08), linear's O(h^2 / 8) (~8.5e-3, i.e. ~0.34 here).
TEST(Interp, CubicFollowsASmoothCurve) {
  auto m = MakeModel(Angles(15), {0}, [](std::uint32_t, double) { return false; });
  double cubic_max = 0, linear_max = 0;
  for (double a = 0.3; a < 360; a += 1.7) {
    std::vector<float> gc, gl;
    bool approx = false;
    ASSERT_TRUE(InterpolatedCoefficients(*m, a, InterpMethod::kCubic).Row(*m, 0, gc, approx));
    ASSERT_TRUE(InterpolatedCoefficients(*m, a, InterpMethod::kLinear).Row(*m, 0, gl, approx));
    for (int i = 0; i < 3; ++i) {
      cubic_max = std::max(cubic_max, std::abs(gc[static_cast<std::size_t>(i)] - static_cast<double>(Curve(a, i, 0))));
      linear_max = std::max(linear_max, std::abs(gl[static_cast<std::size_t>(i)] - static_cast<double>(Curve(a, i, 0))));
    }
  }
  std::printf("max error over 40-amplitude sines at 15 deg spacing: cubic %.4f, linear %.4f\n", cubic_max, linear_max);
  EXPECT_LT(cubic_max, 0.08);
  EXPECT_GT(linear_max, 0.2);  // the curve does bend: linear cannot follow it
  EXPECT_LT(cubic_max, linear_max / 4);
}

// Face 1 is not seen from 100 to 170 degrees: its span 90..180 exceeds 2.5 x 15, so there is no
// row there and the nearest pose's row stands in, flagged; face 0 is unaffected.
TEST(Interp, GapWiderThanTheMaxGapFallsBackToTheNearestRow) {
  auto m = MakeModel(Angles(15), {0}, [](std::uint32_t face, double a) { return face == 1 && a > 95 && a < 175; });
  const InterpolatedCoefficients at(*m, 120, InterpMethod::kCubic);
  EXPECT_DOUBLE_EQ(at.max_gap_deg(), 37.5);
  std::vector<float> g;
  bool approx = false;
  ASSERT_TRUE(at.Row(*m, 1, g, approx));
  EXPECT_TRUE(approx);
  const auto& poses = m->model.cells[1].poses;
  const std::size_t r90 = static_cast<std::size_t>(
      std::find_if(poses.begin(), poses.end(), [&](std::uint32_t p) { return m->meta.poses[p].table_angle_deg == 90; }) -
      poses.begin());
  EXPECT_EQ(g, RowOf(*m, 1, r90));
  ASSERT_TRUE(at.Row(*m, 0, g, approx));
  EXPECT_FALSE(approx);
  // Just inside the seen range, next to the gap: interpolated, and the cubic's tangent does not
  // reach across the gap (it stays close to the true curve).
  ASSERT_TRUE(InterpolatedCoefficients(*m, 80, InterpMethod::kCubic).Row(*m, 1, g, approx));
  EXPECT_FALSE(approx);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g[static_cast<std::size_t>(i)], Curve(80, i, 0), 0.5);
  // A wider max gap bridges it.
  InterpOptions wide;
  wide.max_gap_deg = 100;
  ASSERT_TRUE(InterpolatedCoefficients(*m, 120, wide).Row(*m, 1, g, approx));
  EXPECT_FALSE(approx);
}

TEST(Interp, BadInputIsRefused) {
  auto m = MakeModel(Angles(15), {0}, [](std::uint32_t, double) { return false; });
  EXPECT_THROW(InterpolatedCoefficients(*m, std::nan(""), InterpMethod::kCubic), Error);
  EXPECT_THROW(InterpolatedCoefficients(*m, INFINITY, InterpMethod::kLinear), Error);
  EXPECT_THROW(CamFromWorldAtAngle(*m, std::nan("")), Error);
  EXPECT_THROW(ParseInterpMethod("spline"), Error);
  InterpOptions bad;
  bad.max_gap_deg = -1;
  EXPECT_FALSE(bad.Check().ok());
  EXPECT_THROW(InterpolatedCoefficients(*m, 10, bad), Error);
}

// The camera at any angle: the model's poses all come from one cam_from_table, so every angle
// gives cam_from_table * TableFromWorld(angle); at a captured angle the stored pose itself.
TEST(Interp, CameraAtAnyAngle) {
  auto m = MakeModel(Angles(15), {0}, [](std::uint32_t, double) { return false; });
  for (CamPoseMode mode : {CamPoseMode::kBracketing, CamPoseMode::kNearest, CamPoseMode::kMean})
    for (double a : {7.0, 100.5, 359.0, -20.0}) {
      const Pose3 got = CamFromWorldAtAngle(*m, a, -1, mode);
      const Pose3 want = CamFromTable() * TableFromWorld(a);
      EXPECT_LT((got.matrix() - want.matrix()).cwiseAbs().maxCoeff(), 1e-9) << a;
    }
  const Pose3 at30 = CamFromWorldAtAngle(*m, 30.0);
  EXPECT_EQ(std::memcmp(at30.data(), m->meta.poses[2].cam_from_world.data(), 16 * sizeof(double)), 0);
  EXPECT_EQ(CapturedPoseAt(*m, 30.0 + 1e-9), 2u);
  EXPECT_EQ(CapturedPoseAt(*m, 31.0), SIZE_MAX);
  EXPECT_DOUBLE_EQ(CaptureAngleStep(*m), 15.0);
}

// Two lights: one cell record per (triangle, light), found by the light; rows by light.
TEST(MultiLight, ModelMapsFaceAndLightToItsCell) {
  auto m = MakeModel(Angles(30), {0, 1}, [](std::uint32_t, double) { return false; });
  ASSERT_EQ(m->lights(), (std::vector<int>{0, 1}));
  EXPECT_EQ(m->CellOfFace(0)[1], 1);
  EXPECT_EQ(m->CellOfFace(1)[0], 2);
  EXPECT_EQ(m->CellOfFace(-1)[0], 0);
  EXPECT_THROW(m->LightIndex(7), Error);
  // Light 1's cell at a captured angle: its own row (light 1's curve), exact.
  std::vector<float> g;
  bool approx = true;
  ASSERT_TRUE(InterpolatedCoefficients(*m, 60, InterpMethod::kCubic, 1).Row(*m, 2, g, approx));
  EXPECT_FALSE(approx);
  EXPECT_EQ(g[0], Curve(60, 0, 1));
  EXPECT_EQ(m->NearestPose(61, 1), 12u + 2u);
  // Old meta: one "light_id", no "lights".
  nlohmann::json j = MetaFor(Angles(30), {3}).ToJson();
  j.erase("lights");
  j["light_id"] = 3;
  EXPECT_EQ(CellModelMeta::FromJson(j).lights, std::vector<int>{3});
  // A record mixing two lights' poses is refused.
  Model bad;
  bad.meta = MetaFor(Angles(30), {0, 1}).ToJson();
  bad.pose_count = 24;
  ModelCell c;
  c.cell_id = 0;
  c.extra = {2};
  c.poses = {0, 12};
  c.basis.mean = {1.0f};
  c.basis.V = Eigen::MatrixXf::Identity(CellLayout{2, ChromaLayout::k411}.dims(), 1);
  c.basis.G = Eigen::MatrixXf::Zero(2, 1);
  bad.cells.push_back(c);
  EXPECT_THROW(SynthModel::Open(std::move(bad), TwoTriangles()), Error);
}

// --- Simulated captures ---------------------------------------------------------------------

FrameLoader Loader(const std::vector<RgbImage>& images) {
  return [&images](std::size_t i) { return images[i]; };
}

nlohmann::json CompressFrames(const TriMesh& mesh, const std::vector<CellFrame>& frames,
                              const std::vector<RgbImage>& images, const std::string& out) {
  CompressJobOptions o;
  o.out = out;
  o.cells.texel_px = 0.5;
  o.cells.progress_every = 0;
  o.write.encoding = ParseModelEncoding("f32");
  const std::string mesh_path = out + ".mesh.ply";
  EXPECT_TRUE(WriteMeshPly(mesh_path, mesh).ok());
  return RunCompressJob(mesh, mesh_path, frames, Loader(images), o);
}

// At a captured angle, interpolation (either method, and the camera from the angle) draws the
// very image the captured pose draws.
TEST(SimInterp, CapturedAngleImageIsBitIdentical) {
  const test::SimCapture& c = test::SmallSimCapture();
  test::TempFolder tmp;
  CompressFrames(c.scene->Mesh(), c.frames, c.images, tmp.path() + "/m.etex");
  auto m = SynthModel::Open(ReadModel(tmp.path() + "/m.etex"), c.scene->Mesh());
  for (std::size_t p : {0u, 3u, 7u}) {
    const double a = c.frames[p].table_angle_deg;
    const SynthImage want = RenderView(*m, c.frames[p].cam_from_world, c.frames[p].intrinsics, CapturedPoseCoefficients(p));
    for (InterpMethod method : {InterpMethod::kLinear, InterpMethod::kCubic}) {
      const SynthImage got = RenderView(*m, CamFromWorldAtAngle(*m, a), IntrinsicsAtAngle(*m, a),
                                        InterpolatedCoefficients(*m, a, method));
      EXPECT_EQ(got.rgb.data, want.rgb.data) << p;
      EXPECT_EQ(got.alpha, want.alpha);
    }
  }
  // Between captured angles (45 degrees apart here) the picture differs from both neighbours.
  const SynthImage mid = RenderView(*m, CamFromWorldAtAngle(*m, 22.5), IntrinsicsAtAngle(*m, 22.5),
                                    InterpolatedCoefficients(*m, 22.5, InterpMethod::kCubic));
  EXPECT_NE(mid.rgb.data, c.images[0].data);
}

// A capture under light 0 and under light 1 (the sequencer's two-lights profile: one pass per
// light), and the truth with both lights on at once, rendered by the sim scene in a dark room
// (ambient 0: a light-independent term would be counted once per light by any sum).
struct TwoLightCapture {
  std::shared_ptr<const hal::sim::Scene> scene;
  std::vector<CellFrame> frames;  // light 0's, then light 1's
  std::vector<RgbImage> images;
  std::vector<RgbImage> both;     // per angle, both lights on
  std::vector<RgbImage> real_single[2];
  test::TempFolder tmp;
  nlohmann::json metrics;
  std::string model;
};

const TwoLightCapture& TwoLights() {
  static std::unique_ptr<TwoLightCapture> cached;
  if (cached) return *cached;
  auto c = std::make_unique<TwoLightCapture>();
  const test::SimCapture& base = test::SmallSimCapture();
  RigConfig config = base.config;
  config.sim.ambient = 0.0;
  EXPECT_TRUE(hal::sim::MakeScene(config, c->scene).ok());
  const int count = 8;
  std::uint64_t seq = 1;
  auto render = [&](double a, std::vector<int> on, std::uint64_t seed) {
    hal::sim::RenderRequest req = test::RequestAt(config, a);
    req.lights_on = std::move(on);
    req.noise_seed = seed;
    RgbImage img;
    img.width = req.intrinsics.width;
    img.height = req.intrinsics.height;
    img.data = c->scene->RenderColour(req);
    return img;
  };
  for (int light : {0, 1})
    for (int i = 0; i < count; ++i) {
      const double a = i * 45.0;
      CellFrame f = base.frames[static_cast<std::size_t>(i)];
      f.seq = seq++;
      f.light_id = light;
      c->frames.push_back(f);
      c->images.push_back(render(a, {light}, f.seq * 31));
      c->real_single[light].push_back(c->images.back());
    }
  for (int i = 0; i < count; ++i) c->both.push_back(render(i * 45.0, {0, 1}, 1000 + static_cast<std::uint64_t>(i)));
  c->model = c->tmp.path() + "/two.etex";
  c->metrics = CompressFrames(c->scene->Mesh(), c->frames, c->images, c->model);
  cached = std::move(c);
  return *cached;
}

TEST(MultiLight, CompressGivesPerLightCellsAndMetrics) {
  const TwoLightCapture& c = TwoLights();
  const nlohmann::json& j = c.metrics;
  ASSERT_TRUE(j.contains("lights"));
  ASSERT_EQ(j["lights"].size(), 2u);
  for (const char* k : {"cells", "poses", "avg_dims", "compression_ratio", "essential_ratio", "error_per_pixel",
                        "psnr_db", "seconds"}) {
    EXPECT_TRUE(j[k].is_number()) << k;
    for (const auto& l : j["lights"]) EXPECT_TRUE(l[k].is_number()) << "light " << l["light_id"] << " " << k;
  }
  EXPECT_EQ(j["poses"].get<int>(), 16);
  EXPECT_EQ(j["lights"][0]["poses"].get<int>(), 8);
  EXPECT_EQ(j["lights"][0]["cells"].get<int>() + j["lights"][1]["cells"].get<int>(), j["cells"].get<int>());
  auto m = SynthModel::Open(ReadModel(c.model), c.scene->Mesh());
  EXPECT_EQ(m->lights(), (std::vector<int>{0, 1}));
  for (std::size_t cell = 0; cell < m->model.cells.size(); ++cell)
    for (std::uint32_t p : m->model.cells[cell].poses) ASSERT_EQ(m->meta.poses[p].light_id, m->light_of_cell[cell]);
  std::printf("two lights: error per pixel %.3f (light 0 %.3f, light 1 %.3f), cells %d\n",
              j["error_per_pixel"].get<double>(), j["lights"][0]["error_per_pixel"].get<double>(),
              j["lights"][1]["error_per_pixel"].get<double>(), j["cells"].get<int>());
}

// synth with lights 0 and 1, weights 1 and 1, against the sim's rendering with both lights on.
// Floor: the two real single-light images summed (linear light) vs the truth: camera noise
// (three independent draws) and 8-bit rounding. The synthesis adds each light's own synthesis
// error (measured ~3 per pixel at 160x120, see SimSynthesis); bound: the floor plus the larger
// single-light synthesis error plus 1. Summing 0..255 codes instead (wrong for an sRGB camera)
// errs far more.
TEST(MultiLight, SumOfLightsMatchesBothLightsOn) {
  const TwoLightCapture& c = TwoLights();
  auto m = SynthModel::Open(ReadModel(c.model), c.scene->Mesh());
  ErrorStats synth_sum, values_sum, floor, single[2];
  for (std::size_t i : {1u, 4u, 6u}) {
    const CellFrame& f = c.frames[i];
    const double a = f.table_angle_deg;
    const InterpolatedCoefficients g0(*m, a, InterpMethod::kCubic, 0), g1(*m, a, InterpMethod::kCubic, 1);
    const SynthImage s = RenderLightSum(*m, f.cam_from_world, f.intrinsics, {0, 1}, {1.0, 1.0}, {&g0, &g1});
    synth_sum.Add(CompareImages(c.both[i], s));
    const SynthImage v = RenderLightSum(*m, f.cam_from_world, f.intrinsics, {0, 1}, {1.0, 1.0}, {&g0, &g1},
                                        LightSumSpace::kValues);
    values_sum.Add(CompareImages(c.both[i], v));
    SynthImage r0, r1;
    r0.rgb = c.real_single[0][i];
    r1.rgb = c.real_single[1][i];
    for (SynthImage* r : {&r0, &r1}) {
      r->alpha.assign(r->rgb.data.size() / 3, 0);
      r->source.assign(r->rgb.data.size() / 3, kPixelBackground);
      for (std::size_t p = 0; p < r->alpha.size(); ++p)
        if (r->rgb.data[3 * p] | r->rgb.data[3 * p + 1] | r->rgb.data[3 * p + 2]) r->alpha[p] = 255, r->source[p] = kPixelOwnRow;
    }
    floor.Add(CompareImages(c.both[i], SumImages({r0, r1}, {1.0, 1.0})));
    for (int l : {0, 1}) {
      RenderOptions o;
      o.light_id = l;
      single[l].Add(CompareImages(c.real_single[l][i], RenderView(*m, f.cam_from_world, f.intrinsics, l ? g1 : g0, o)));
    }
  }
  const double bound = floor.ErrorPerPixel() + std::max(single[0].ErrorPerPixel(), single[1].ErrorPerPixel()) + 1.0;
  std::printf("both lights: synthesised sum %.3f (PSNR %.2f dB), 0..255 sum %.3f, real-image sum %.3f, "
              "single-light synthesis %.3f / %.3f, bound %.3f\n",
              synth_sum.ErrorPerPixel(), synth_sum.PsnrDb(), values_sum.ErrorPerPixel(), floor.ErrorPerPixel(),
              single[0].ErrorPerPixel(), single[1].ErrorPerPixel(), bound);
  EXPECT_GT(synth_sum.pixels, 2000u);
  EXPECT_LT(floor.ErrorPerPixel(), 1.5);
  EXPECT_LT(synth_sum.ErrorPerPixel(), bound);
  EXPECT_LT(synth_sum.ErrorPerPixel(), 5.0);
  EXPECT_GT(values_sum.ErrorPerPixel(), synth_sum.ErrorPerPixel() + 2.0);
  // One light alone is far from both on: the sum is doing the work.
  EXPECT_GT(CompareImages(c.both[4], RenderView(*m, c.frames[4].cam_from_world, c.frames[4].intrinsics,
                                                CapturedPoseCoefficients(4))).ErrorPerPixel(),
            synth_sum.ErrorPerPixel() + 3.0);
  // Bad requests.
  const InterpolatedCoefficients g(*m, 0.0, InterpMethod::kCubic);
  EXPECT_THROW(RenderLightSum(*m, c.frames[0].cam_from_world, c.frames[0].intrinsics, {0, 1}, {1.0}, {&g, &g}), Error);
  EXPECT_THROW(RenderLightSum(*m, c.frames[0].cam_from_world, c.frames[0].intrinsics, {0, 5}, {1.0, 1.0}, {&g, &g}),
               Error);
  EXPECT_THROW(RenderLightSum(*m, c.frames[0].cam_from_world, c.frames[0].intrinsics, {0}, {std::nan("")}, {&g}),
               Error);
}

int RunCmd(const std::string& cmd) {
  const int rc = std::system((cmd + " 2>/dev/null").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The etex commands on the two-light model: interp's frames and index, exactness through the
// CLI, synth's light sum, and every bad input refused with the usage exit code (2).
TEST(MultiLight, EtexInterpAndSynthCommands) {
  const std::string etex = std::string(ER_BIN_DIR) + "/etex";
  if (!std::filesystem::exists(etex)) GTEST_SKIP() << etex << " not built";
  const TwoLightCapture& c = TwoLights();
  test::TempFolder tmp;
  const std::string dir = tmp.path() + "/interp";
  ASSERT_EQ(RunCmd(etex + " interp " + c.model + " --step 22.5 --from 0 --to 90 --light 1 --out " + dir), 0);
  std::ifstream in(dir + "/index.json");
  const nlohmann::json index = nlohmann::json::parse(in);
  ASSERT_EQ(index["frames"].size(), 5u);
  for (int i = 0; i < 5; ++i) {
    const auto& f = index["frames"][static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(f["angle_deg"].get<double>(), 22.5 * i);
    EXPECT_EQ(f["captured"].get<bool>(), i % 2 == 0);
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f["file"].get<std::string>()));
  }
  EXPECT_EQ(index["frames"][1]["file"], "interp_022500.png");
  // Frame at 45 degrees = synth of light 1's captured pose at 45 degrees (model pose 8 + 1).
  ASSERT_EQ(RunCmd(etex + " synth " + c.model + " --frame 9 --out " + tmp.path() + "/f9.png"), 0);
  RgbImage a, b;
  ASSERT_TRUE(ReadPng(dir + "/interp_045000.png", a).ok());
  ASSERT_TRUE(ReadPng(tmp.path() + "/f9.png", b).ok());
  EXPECT_EQ(a.data, b.data);
  ASSERT_EQ(RunCmd(etex + " synth " + c.model + " --angle 45 --lights 0,1 --weights 1,0.5 --out " + tmp.path() + "/s.png"), 0);
  EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/s.png"));
  const std::string o = " --out " + tmp.path() + "/bad.png";
  EXPECT_EQ(RunCmd(etex + " synth " + c.model + " --angle 45 --lights 0,1 --weights 1" + o), 2);
  EXPECT_EQ(RunCmd(etex + " synth " + c.model + " --angle 45 --lights 0,7" + o), 2);
  EXPECT_EQ(RunCmd(etex + " synth " + c.model + " --angle nan" + o), 2);
  EXPECT_EQ(RunCmd(etex + " synth " + c.model + " --angle 10 --method spline" + o), 2);
  EXPECT_EQ(RunCmd(etex + " synth " + c.model + " --angle 10 --lights 0 --weights inf" + o), 2);
  EXPECT_EQ(RunCmd(etex + " interp " + c.model + " --step -1 --out " + tmp.path() + "/x"), 2);
  EXPECT_EQ(RunCmd(etex + " interp " + c.model + " --step 0 --out " + tmp.path() + "/x"), 2);
  EXPECT_EQ(RunCmd(etex + " interp " + c.model + " --step 10 --light 4 --out " + tmp.path() + "/x"), 2);
  EXPECT_EQ(RunCmd(etex + " interp " + c.model + " --step 10 --from nan --out " + tmp.path() + "/x"), 2);
  EXPECT_FALSE(std::filesystem::exists(tmp.path() + "/bad.png"));
}

}  // namespace
}  // namespace er
