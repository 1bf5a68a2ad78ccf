// The calibrated light in the alignment: the cast-shadow test against a known occluder, the
// predicted shading on a sphere against its closed form, the rig config's refusals of a bad
// calibration.lights entry (naming the field), calibration.json's lights as the aligner reads
// them, and recovery of a perturbation with the light's property on the small simulated rig.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "common/image_io.h"
#include "common/raycast/ray_caster.h"
#include "common/rig_config.h"
#include "hal/sim/scene.h"
#include "host/align/align_stage.h"
#include "host/align/frame_aligner.h"
#include "host/align/frame_sample.h"
#include "host/align/light_model.h"
#include "host/align/reprojection.h"
#include "tests/support/small_sim_align.h"
#include "tests/support/small_sim_json.h"

namespace er {
namespace {

// Adds an axis-aligned square at height z (normal +z), centre (cx, cy), half-size h.
void AddSquare(TriMesh& m, float cx, float cy, float z, float h) {
  const int b = static_cast<int>(m.vertices.size());
  for (auto [dx, dy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    m.vertices.emplace_back(cx + dx * h, cy + dy * h, z);
    m.normals.emplace_back(0, 0, 1);
    m.reflectance.push_back(0.5f);
  }
  m.faces.emplace_back(b, b + 1, b + 2);
  m.faces.emplace_back(b, b + 2, b + 3);
}

TEST(AlignLight, CastShadowDropsThePointBehindAnOccluder) {
  // A floor (z = 0) and a small plate 0.1 m above it at x = 0.1; the light is up and to +x, the
  // camera up and to -x, so the plate hides the floor point at the origin from the light only.
  TriMesh m;
  AddSquare(m, 0, 0, 0, 1.0f);
  AddSquare(m, 0.1f, 0, 0.1f, 0.03f);
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(m, caster).ok());
  const SurfacePool pool(m, *caster, 2000, 1);
  const Vec3 light(1.0, 0, 1.0);
  SurfacePoint behind;
  behind.p = Eigen::Vector3f(0, 0, 0);
  behind.n = Eigen::Vector3f(0, 0, 1);
  SurfacePoint open = behind;
  open.p = Eigen::Vector3f(-0.3f, 0.3f, 0);
  EXPECT_TRUE(pool.InCastShadow(behind, light));
  EXPECT_FALSE(pool.InCastShadow(open, light));
  // Facing away from the light is an attached shadow, not a cast one.
  SurfacePoint away = open;
  away.n = Eigen::Vector3f(0, 0, -1);
  EXPECT_FALSE(pool.InCastShadow(away, light));

  // The camera sees the point; with the light's shadow test it is left out.
  const Intrinsics k{200, 200, 200, 200, 100, 100};
  const Vec3 eye(-1.0, 0, 1.0);
  const Mat3 r = Eigen::AngleAxisd(-M_PI / 4, Vec3::UnitY()).toRotationMatrix();  // looks along (1, 0, -1)
  Pose3 world_from_cam = Pose3::Identity();
  world_from_cam.linear() = r * Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  world_from_cam.translation() = eye;
  const Pose3 cam_from_world = world_from_cam.inverse();
  ASSERT_GT((cam_from_world * Vec3::Zero()).z(), 0);
  EXPECT_TRUE(pool.Visible(behind, cam_from_world, k, 2));
  EXPECT_FALSE(pool.Visible(behind, cam_from_world, k, 2, nullptr, &light));
  EXPECT_TRUE(pool.Visible(open, cam_from_world, k, 2, nullptr, &light));
}

// A UV sphere of radius 0.1 about the origin with exact normals and reflectance 0.4.
TriMesh Sphere() {
  TriMesh m;
  const int nu = 128, nv = 64;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
      const Eigen::Vector3f n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      m.vertices.push_back(0.1f * n);
      m.normals.push_back(n);
      m.reflectance.push_back(0.4f);
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = j * nu + i, b = j * nu + (i + 1) % nu, c = a + nu, d = b + nu;
      m.faces.emplace_back(a, c, d);
      m.faces.emplace_back(a, d, b);
    }
  return m;
}

TEST(AlignLight, PredictedShadingOnASphereIsLambertAndAmbient) {
  const TriMesh m = Sphere();
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(m, caster).ok());
  const SurfacePool pool(m, *caster, 20000, 2);
  AlignOptions o;
  o.use_normal = false;
  o.light_shading = true;
  o.light_shadows = false;
  o.shading_ambient = 0.1;
  o.min_facing = 0;
  // The camera 1 m up +z looking down; the light 1 m out along +x, so half the seen cap is lit.
  const Intrinsics k{200, 200, 400, 400, 100, 100};
  Pose3 cam_from_world = Pose3::Identity();
  cam_from_world.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  cam_from_world.translation() = Vec3(0, 0, 1.0);
  const Vec3 light(1.0, 0, 0);
  const AlignImage image(RgbImage{200, 200, std::vector<std::uint8_t>(200 * 200 * 3, 128)}, 1, -1);
  std::mt19937_64 rng(4);
  std::vector<int> idx;
  pool.DrawVisible(cam_from_world, k, 2, 400, rng, idx, 20000);
  ASSERT_GT(idx.size(), 300u);
  MiSample s;
  BuildSample({&pool, &image, k, &light}, idx, cam_from_world, o, 0, nullptr, s);
  ASSERT_EQ(s.du, 2);  // reflectance, shading
  int lit = 0, dark = 0;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    const Vec3 p = pool.points()[idx[i]].p.cast<double>();
    const Vec3 n = p.normalized();
    const Vec3 l = (light - p).normalized();
    // Falloff is 1 at the centre: |L|^2 / |L - p|^2.
    const double e = light.squaredNorm() / (light - p).squaredNorm();
    const double expected = 0.4 * (0.1 + e * std::max(0.0, n.dot(l)));
    // The facets' interpolated normals are within ~1.4 degrees of the sphere's.
    EXPECT_NEAR(s.u[i * 2 + 1], expected, 0.012) << "point " << p.transpose();
    EXPECT_NEAR(s.u[i * 2], 0.4, 1e-5);
    if (n.dot(l) > 0.05) ++lit;
    if (n.dot(l) < -0.05) ++dark;
  }
  EXPECT_GT(lit, 50);
  EXPECT_GT(dark, 50);
  // The highlight: with the camera and the light both along +z it peaks at the sphere's top.
  o.shading_specular = 0.5;
  SurfacePoint top;
  top.p = Eigen::Vector3f(0, 0, 0.1f);
  top.n = Eigen::Vector3f(0, 0, 1);
  top.reflectance = 0.4f;
  const Vec3 over(0, 0, 1.0);
  const double e = 1.0 / (0.9 * 0.9);
  EXPECT_NEAR(PredictedShading(top, true, over, 1.0, over, o, false), 0.4 * (0.1 + e) + 0.5 * e, 1e-6);
  EXPECT_NEAR(PredictedShading(top, true, over, 1.0, over, o, true), 0.4 * 0.1, 1e-9);
}

Status ParseWithLights(const nlohmann::json& lights) {
  nlohmann::json j = test::SmallSimRigJson();
  j["calibration"]["lights"] = lights;
  RigConfig c;
  return ParseRigConfig(j, c, "test");
}

TEST(AlignLight, RigConfigRefusesBadCalibrationLightsNamingTheField) {
  RigConfig c;
  ASSERT_TRUE(ParseRigConfig(test::SmallSimRigJson(), c, "test").ok());
  ASSERT_EQ(c.calibration.lights.size(), 2u);  // sim.json records its lights
  ASSERT_FALSE(c.sim.lights.empty());
  // ... off their truth, as a measured light is: by centimetres.
  const Vec3 truth(c.sim.lights[0].position_table[0], c.sim.lights[0].position_table[1], c.sim.lights[0].position_table[2]);
  const double err = (c.calibration.lights[0].position_table - truth).norm();
  EXPECT_GT(err, 0.01);
  EXPECT_LT(err, 0.1);
  const nlohmann::json written = c.calibration.ToJson();
  ASSERT_TRUE(written.contains("lights"));
  EXPECT_EQ(ReadLightCalibration(written).at(0), c.calibration.lights[0].position_table);

  struct Case {
    nlohmann::json lights;
    const char* field;
  };
  const Case cases[] = {
      {{{{"id", 5}, {"position_table", {0.4, -0.5, 0.6}}}}, "$.calibration.lights[0].id"},
      {{{{"id", 0}, {"position_table", {0.4, -0.5, 0.6}}}, {{"id", 0}, {"position_table", {0.4, -0.5, 0.6}}}},
       "$.calibration.lights[1].id"},
      {{{{"id", 0}, {"position_table", {0.4, -0.5}}}}, "$.calibration.lights[0].position_table"},
      {{{{"id", 0}, {"position_table", {400, -0.5, 0.6}}}}, "$.calibration.lights[0].position_table"},
      {{{{"id", 0}}}, "$.calibration.lights[0].position_table"},
      {{{{"id", 0}, {"position_table", {0.4, -0.5, 0.6}}, {"colour", 1}}}, "$.calibration.lights[0].colour"},
  };
  for (const Case& t : cases) {
    const Status s = ParseWithLights(t.lights);
    EXPECT_FALSE(s.ok()) << t.lights.dump();
    EXPECT_NE(s.message().find(t.field), std::string::npos) << s.message();
  }
  EXPECT_TRUE(ParseWithLights(nlohmann::json::array()).ok());

  // calibration.json as the aligner reads it: absent is none, malformed names the entry.
  EXPECT_TRUE(ReadLightCalibration(nlohmann::json::object()).empty());
  try {
    ReadLightCalibration({{"lights", {{{"id", 0}, {"position_table", {1, 2}}}}}});
    ADD_FAILURE() << "accepted a 2-vector position";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("$.lights[0].position_table"), std::string::npos) << e.what();
  }
}

// The small simulated rig (160x120) rendered at its recorded calibration, lit by its true light.
TEST(AlignLight, RecoversPerturbationWithTheLightsShading) {
  RigConfig config;
  ASSERT_TRUE(ParseRigConfig(test::SmallSimRigJson(), config, "small").ok());
  std::shared_ptr<const hal::sim::Scene> scene;
  ASSERT_TRUE(hal::sim::MakeScene(config, scene).ok());
  const AlignModel model(scene->Mesh(), AlignOptions{}, "sim");
  const Intrinsics k = config.calibration.camera;
  AlignOptions o = test::SmallSimAlignOptions();
  // The light's shading alone, so the recovery rests on it.
  o.use_reflectance = false;
  o.use_normal = false;
  o.light_shading = true;
  o.light_shadows = true;
  o.silhouette = SilhouetteUse::kOff;
  ASSERT_TRUE(o.Check().ok());
  std::vector<Eigen::Vector3f> verts;
  for (std::size_t i = 0; i < model.mesh().vertices.size(); i += 3) verts.push_back(model.mesh().vertices[i]);
  std::mt19937_64 rng(21);
  for (double angle : {30.0, 200.0}) {
    const test::SmallSimFrame frame = test::RenderSmallSimFrame(*scene, config, angle);
    const hal::sim::RenderRequest& r = frame.request;
    AlignImage image(frame.image, 1, o.background_level);
    // 4 px at 160x120 is 16 px at the default 640x480.
    const Pose3 start = PerturbToRms(verts, r.cam_from_world, k, model.pool().centre(), model.pool().radius(), 4.0, rng);
    const Vec3 light = LightInWorld(config.calibration.lights[0].position_table, r.table_from_world);
    const AlignResult res = AlignFrame(model.pool(), image, k, start, o, 9, &light);
    EXPECT_LT(RmsReprojectionPx(verts, res.cam_from_world, r.cam_from_world, k), 0.35) << "angle " << angle;
    EXPECT_GT(res.mi_after, res.mi_before) << "angle " << angle;
  }
  // Without a calibrated light that leaves no model property: refused, not silently run.
  AlignImage blank(RgbImage{k.width, k.height, std::vector<std::uint8_t>(k.width * k.height * 3, 90)}, 1, -1);
  EXPECT_THROW(AlignFrame(model.pool(), blank, k, config.calibration.cam_from_table, o, 9, nullptr), Error);
}

}  // namespace
}  // namespace er
