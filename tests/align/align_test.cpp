// The alignment stage against known answers: the Parzen MI of correlated Gaussians against its
// closed form, the analytic MI gradient against finite differences, recovery of known pose
// perturbations on a small simulated capture (per frame and rig-wide), and every refusal.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <random>

#include "common/image_io.h"
#include "common/rig_config.h"
#include "hal/sim/scene.h"
#include "host/align/align_stage.h"
#include "host/align/frame_sample.h"
#include "host/align/histogram_mi.h"
#include "host/align/parzen_mi.h"
#include "host/align/pose_param.h"
#include "host/align/reprojection.h"
#include "tests/support/small_sim_json.h"

namespace er {
namespace {

// A scene at 320x240 (the default rig's intrinsics scaled by half), rendered on demand.
struct SmallScene {
  RigConfig config;
  std::shared_ptr<const hal::sim::Scene> scene;
  Intrinsics k;

  SmallScene() {
    config = test::SimRigConfig();
    Intrinsics& c = config.calibration.camera;
    c = {320, 240, c.fx / 2, c.fy / 2, c.cx / 2, c.cy / 2};
    config.camera.width = 320;
    config.camera.height = 240;
    k = c;
    const Status s = hal::sim::MakeScene(config, scene);
    EXPECT_TRUE(s.ok()) << s.ToString();
  }
  Pose3 TruePose(double angle_deg) const { return config.calibration.cam_from_table * TableFromWorld(angle_deg); }
  RgbImage Render(double angle_deg) const {
    hal::sim::RenderRequest r;
    r.table_from_world = TableFromWorld(angle_deg);
    r.cam_from_world = TruePose(angle_deg);
    r.intrinsics = k;
    r.lights_on = {0};
    r.supersample = 1;
    r.noise_sigma = 0.8;
    r.noise_seed = 3;
    RgbImage img;
    img.width = k.width;
    img.height = k.height;
    img.data = scene->RenderColour(r);
    return img;
  }
};

class AlignTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new SmallScene();
    model_ = new AlignModel(scene_->scene->Mesh(), AlignOptions{}, "sim");
  }
  static void TearDownTestSuite() {
    delete model_;
    delete scene_;
  }
  // Options scaled to 320x240: half the default smoothing.
  static AlignOptions SmallOptions() {
    AlignOptions o;
    o.smoothing_px = {4, 2, 1, 0.5};
    o.iterations = {150, 150, 150, 200};
    o.rig_iterations = {60, 60, 60, 100};
    return o;
  }
  static std::vector<Eigen::Vector3f> Vertices() {
    std::vector<Eigen::Vector3f> v;
    const auto& all = model_->mesh().vertices;
    for (std::size_t i = 0; i < all.size(); i += 3) v.push_back(all[i]);
    return v;
  }
  static SmallScene* scene_;
  static AlignModel* model_;
};
SmallScene* AlignTest::scene_ = nullptr;
AlignModel* AlignTest::model_ = nullptr;

// Two correlated standard Gaussians have I = -0.5 log(1 - rho^2). The estimate averages, over
// B drawn from the true density, the log of Gaussian-kernel densities, so its expectation is
// the cross-entropy form below (S = Sigma + h^2 I), which tends to the closed form as h -> 0.
double ExpectedParzenMi(double rho, double h) {
  const double s = 1 + h * h, det = s * s - rho * rho;
  const double trace = (2 * s - 2 * rho * rho) / det;
  return -0.5 * std::log(det) + std::log(s) - 0.5 * trace + 1 / s;
}

TEST(ParzenMi, MatchesClosedFormForCorrelatedGaussians) {
  for (double h : {0.15, 0.3}) {
    for (double rho : {0.0, 0.5, 0.8, 0.95}) {
      std::mt19937_64 rng(42);
      std::normal_distribution<double> g;
      auto draw = [&](int n) {
        MiSample s;
        s.du = s.dv = 1;
        for (int i = 0; i < n; ++i) {
          const double a = g(rng), b = rho * a + std::sqrt(1 - rho * rho) * g(rng);
          s.u.push_back(static_cast<float>(a));
          s.v.push_back(static_cast<float>(b));
        }
        return s;
      };
      const MiSample a = draw(3000), b = draw(3000);
      const ParzenKernel k{{1 / (h * h)}, {1 / (h * h)}};
      const double est = ParzenMutualInformation(a, b, k);
      const double exact = -0.5 * std::log(1 - rho * rho);
      EXPECT_NEAR(est, ExpectedParzenMi(rho, h), 0.04 + 0.04 * exact) << "rho " << rho << " h " << h;
      if (h < 0.2) EXPECT_NEAR(est, exact, 0.06 + 0.06 * exact) << "rho " << rho << " h " << h;
    }
  }
  EXPECT_NEAR(ExpectedParzenMi(0.9, 1e-4), -0.5 * std::log(1 - 0.81), 1e-6);
}

TEST(HistogramMi, IndependentIsNearZeroAndCopyIsEntropy) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  JointHistogram ind(64, 0, 1), same(64, 0, 1);
  for (int i = 0; i < 200000; ++i) {
    const float a = u(rng);
    ind.Add(a, u(rng));
    same.Add((std::floor(a * 64) + 0.5f) / 64, (std::floor(a * 64) + 0.5f) / 64);
  }
  EXPECT_LT(ind.MutualInformation(), 0.02);
  EXPECT_NEAR(same.MutualInformation(), std::log(64.0), 0.02);  // u decides v's bin: I = H(u)
}

// Eq. 6 against central differences of Eq. 5's estimate, samples held fixed: exactly with the
// interpolant's own derivative, and in direction with the smoother gradient the search uses.
struct GradientCheck {
  Eigen::VectorXd analytic, fd;
};

GradientCheck CheckGradient(const SmallScene& scene, const AlignModel& model, bool exact, double background) {
  AlignOptions o;
  o.background_level = background;
  const double angle = 40;
  AlignImage img(scene.Render(angle), 1, o.background_level);
  img.SetSmoothing(1.5);
  img.set_exact_gradient(exact);
  const SurfacePool& pool = model.pool();
  const Pose3 truth = scene.TruePose(angle);
  const Vec3 c0 = truth * pool.centre();
  const PixelScales ps = ScalesFor(c0.z(), pool.radius(), scene.k);
  Vec6 off;
  off << 1.5, -1.0, 0.8, 2.0, -1.5, 1.0;
  const Pose3 pose = ApplyLocal(truth, c0, off, ps);
  const Vec3 c = pose * pool.centre();
  const FrameView view{&pool, &img, scene.k};
  std::mt19937_64 rng(9);
  const ParzenKernel kernel = MakeKernel(pool, o, ImageSpread(view, pose, o, 400, rng));
  std::vector<int> ia, ib;
  pool.DrawVisible(pose, scene.k, o.border_px, 300, rng, ia, 10000);
  pool.DrawVisible(pose, scene.k, o.border_px, 300, rng, ib, 10000);
  EXPECT_GE(ia.size(), 250u);
  const PointJacobian jac = [&](const Vec3&, const Vec3& pc, Eigen::Matrix<double, 3, Eigen::Dynamic>& j) {
    LocalJacobian(pc, c, ps, j, 0);
  };
  MiSample a, b;
  BuildSample(view, ia, pose, o, 6, &jac, a);
  BuildSample(view, ib, pose, o, 6, &jac, b);
  GradientCheck out;
  ParzenMutualInformation(a, b, kernel, &out.analytic);
  out.fd.resize(6);
  for (int p = 0; p < 6; ++p) {
    Vec6 d = Vec6::Zero();
    d[p] = 0.02;
    MiSample a1, b1, a2, b2;
    const Pose3 plus = ApplyLocal(pose, c, d, ps), minus = ApplyLocal(pose, c, -d, ps);
    BuildSample(view, ia, plus, o, 0, nullptr, a1);
    BuildSample(view, ib, plus, o, 0, nullptr, b1);
    BuildSample(view, ia, minus, o, 0, nullptr, a2);
    BuildSample(view, ib, minus, o, 0, nullptr, b2);
    out.fd[p] = (ParzenMutualInformation(a1, b1, kernel) - ParzenMutualInformation(a2, b2, kernel)) / 0.04;
  }
  return out;
}

TEST_F(AlignTest, GradientMatchesFiniteDifferences) {
  const GradientCheck e = CheckGradient(*scene_, *model_, true, AlignOptions{}.background_level);
  ASSERT_GT(e.fd.norm(), 1e-4);
  EXPECT_LT((e.analytic - e.fd).norm(), 0.1 * e.fd.norm()) << "analytic " << e.analytic.transpose()
                                                          << "\nfd " << e.fd.transpose();
  for (double background : {-1.0, AlignOptions{}.background_level}) {
    const GradientCheck c = CheckGradient(*scene_, *model_, false, background);
    EXPECT_GT(c.analytic.dot(c.fd) / (c.analytic.norm() * c.fd.norm()), 0.95)
        << "background " << background << "\nanalytic " << c.analytic.transpose() << "\nfd " << c.fd.transpose();
  }
}

TEST_F(AlignTest, FrameModeRecoversKnownPerturbation) {
  const AlignOptions o = SmallOptions();
  const auto verts = Vertices();
  std::mt19937_64 rng(11);
  for (double angle : {0.0, 120.0, 250.0}) {
    AlignImage img(scene_->Render(angle), 1, o.background_level);
    const Pose3 truth = scene_->TruePose(angle);
    // 6 px at 320x240 is 12 px at the default 640x480.
    const Pose3 start = PerturbToRms(verts, truth, scene_->k, model_->pool().centre(), model_->pool().radius(), 6.0, rng);
    ASSERT_NEAR(RmsReprojectionPx(verts, start, truth, scene_->k), 6.0, 0.3);
    const AlignResult r = AlignFrame(model_->pool(), img, scene_->k, start, o, 5);
    const double e = RmsReprojectionPx(verts, r.cam_from_world, truth, scene_->k);
    EXPECT_LT(e, 0.5) << "angle " << angle;
    EXPECT_GT(r.mi_after, r.mi_before) << "angle " << angle;
    EXPECT_GT(r.iterations, 0);
  }
}

TEST_F(AlignTest, HistogramEstimatorImprovesKnownPerturbation) {
  AlignOptions o = SmallOptions();
  o.estimator = AlignEstimator::kHistogram;
  o.histogram_samples = 4000;
  const auto verts = Vertices();
  std::mt19937_64 rng(12);
  const double angle = 60;
  AlignImage img(scene_->Render(angle), 1, o.background_level);
  const Pose3 truth = scene_->TruePose(angle);
  const Pose3 start = PerturbToRms(verts, truth, scene_->k, model_->pool().centre(), model_->pool().radius(), 3.0, rng);
  const AlignResult r = AlignFrame(model_->pool(), img, scene_->k, start, o, 5);
  EXPECT_LT(RmsReprojectionPx(verts, r.cam_from_world, truth, scene_->k), 1.5);
  EXPECT_GT(r.mi_after, r.mi_before);
}

TEST_F(AlignTest, RigModeRecoversCameraAndAngles) {
  const AlignOptions o = SmallOptions();
  const auto verts = Vertices();
  const std::vector<double> angles{0, 90, 180, 270};
  std::vector<std::unique_ptr<AlignImage>> images;
  std::vector<RigFrame> frames;
  RigState start;
  std::mt19937_64 rng(13);
  std::normal_distribution<double> jitter(0.0, 0.3);
  for (double a : angles) {
    images.push_back(std::make_unique<AlignImage>(scene_->Render(a), 1, o.background_level));
    frames.push_back({images.back().get(), scene_->k});
    start.angle_deg.push_back(a + jitter(rng));
  }
  // The camera moved about the table centre: 5 px RMS in frame 0.
  const Pose3 c_true = scene_->config.calibration.cam_from_table;
  start.cam_from_table =
      PerturbToRms(verts, c_true, scene_->k, Vec3(0, 0, model_->pool().centre().z()), model_->pool().radius(), 5.0, rng);
  double start_worst = 0;
  for (std::size_t f = 0; f < angles.size(); ++f)
    start_worst = std::max(start_worst, RmsReprojectionPx(verts, start.CamFromWorld(f), scene_->TruePose(angles[f]), scene_->k));
  ASSERT_GT(start_worst, 3.0);
  const RigResult r = AlignRig(model_->pool(), frames, start, o, 3);
  for (std::size_t f = 0; f < angles.size(); ++f)
    EXPECT_LT(RmsReprojectionPx(verts, r.frames[f].cam_from_world, scene_->TruePose(angles[f]), scene_->k), 0.6)
        << "frame " << f;
}

// ---- refusals ----

TEST_F(AlignTest, RefusesMeshWithoutReflectance) {
  TriMesh m = model_->mesh();
  m.reflectance.clear();
  try {
    AlignModel bad(m, AlignOptions{}, "plain.ply");
    FAIL() << "accepted a mesh without reflectance";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), Code::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("reflectance"), std::string::npos) << e.what();
  }
  AlignOptions no_refl;
  no_refl.use_reflectance = false;
  EXPECT_NO_THROW(AlignModel(m, no_refl, "plain.ply"));  // fine when it is not asked for
}

TEST_F(AlignTest, RefusesEmptyMesh) {
  try {
    AlignModel bad(TriMesh{}, AlignOptions{}, "empty.ply");
    FAIL() << "accepted an empty mesh";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
}

TEST_F(AlignTest, RefusesImageThatDoesNotSeeTheModel) {
  const AlignOptions o = SmallOptions();
  AlignInput in;
  in.frame.seq = 7;
  in.frame.file = "colour/000007.png";
  in.frame.intrinsics = scene_->k;
  in.image = std::make_shared<AlignImage>(scene_->Render(0), 1, o.background_level);
  // Turned away: the camera looks the other way.
  Pose3 away = scene_->TruePose(0);
  away.prerotate(Eigen::AngleAxisd(M_PI, Vec3::UnitY()));
  in.frame.cam_from_world = away;
  try {
    CheckSeesModel(*model_, in, o);
    FAIL() << "accepted a pose that does not see the model";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not see the model"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("seq 7"), std::string::npos) << e.what();
  }
  // Right pose, but a black image.
  RgbImage black;
  black.width = scene_->k.width;
  black.height = scene_->k.height;
  black.data.assign(black.width * black.height * 3, 0);
  in.image = std::make_shared<AlignImage>(black, 1, o.background_level);
  in.frame.cam_from_world = scene_->TruePose(0);
  try {
    CheckSeesModel(*model_, in, o);
    FAIL() << "accepted a black image";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not see the model"), std::string::npos) << e.what();
  }
}

TEST_F(AlignTest, RefusesNonFinitePoses) {
  const AlignOptions o = SmallOptions();
  AlignImage img(scene_->Render(0), 1, o.background_level);
  Pose3 bad = scene_->TruePose(0);
  bad.translation().x() = std::nan("");
  EXPECT_THROW(AlignFrame(model_->pool(), img, scene_->k, bad, o, 1), Error);
  AlignInput in;
  in.frame.intrinsics = scene_->k;
  in.frame.cam_from_world = bad;
  in.image = std::make_shared<AlignImage>(scene_->Render(0), 1, o.background_level);
  EXPECT_THROW(CheckSeesModel(*model_, in, o), Error);
  RigState st;
  st.cam_from_table = scene_->config.calibration.cam_from_table;
  st.angle_deg = {std::nan("")};
  std::vector<RigFrame> frames{{&img, scene_->k}};
  EXPECT_THROW(AlignRig(model_->pool(), frames, st, o, 1), Error);
}

// Through the stage: a capture folder whose tag carries a non-finite angle is refused before
// any search runs, naming the frame.
TEST_F(AlignTest, StageRefusesNonFiniteTaggedAngle) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "er-align-test-stage";
  std::filesystem::create_directories(dir / "colour");
  Dataset ds;
  ds.dir = dir.string();
  CalibrationConfig cal = scene_->config.calibration;
  ds.calibration = cal.ToJson();
  FrameTag t;
  t.seq = 3;
  t.pass = Pass::kColour;
  t.light_id = 0;
  t.width = scene_->k.width;
  t.height = scene_->k.height;
  t.pixel_format = "RGB24";
  t.measured_angle_deg = std::nan("");
  ds.tags.push_back(t);
  ASSERT_TRUE(WritePng(ds.PathOf(t), scene_->Render(0)).ok());
  try {
    LoadAlignInputs(ds, SmallOptions());
    FAIL() << "accepted a non-finite tagged angle";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(AlignOptions, CheckRejectsBadValues) {
  AlignOptions o;
  EXPECT_TRUE(o.Check().ok());
  o.iterations.pop_back();
  EXPECT_FALSE(o.Check().ok());
  o = AlignOptions{};
  o.use_reflectance = o.use_normal = o.light_shading = false;
  EXPECT_FALSE(o.Check().ok());
  o.light_shading = true;  // a calibrated light's shading alone is a model property
  EXPECT_TRUE(o.Check().ok());
  o = AlignOptions{};
  o.kernel_shading = 0;
  EXPECT_FALSE(o.Check().ok());
  o = AlignOptions{};
  o.shading_ambient = -0.1;
  EXPECT_FALSE(o.Check().ok());
  o = AlignOptions{};
  o.estimator = AlignEstimator::kHistogram;
  o.use_reflectance = false;
  EXPECT_FALSE(o.Check().ok());
  // The silhouette term's settings, each refused with its field named.
  for (auto bad : {+[](AlignOptions& a) { a.silhouette_pairs = 4; }, +[](AlignOptions& a) { a.silhouette_weight = 0; },
                   +[](AlignOptions& a) { a.silhouette_offset_px = 0; },
                   +[](AlignOptions& a) { a.silhouette_min_sigma_px = -1; },
                   +[](AlignOptions& a) { a.silhouette_rim_facing = 1; },
                   +[](AlignOptions& a) { a.silhouette_level = 1; }}) {
    o = AlignOptions{};
    bad(o);
    const Status st = o.Check();
    EXPECT_FALSE(st.ok());
    EXPECT_NE(st.message().find("silhouette_"), std::string::npos) << st.message();
  }
}

}  // namespace
}  // namespace er
