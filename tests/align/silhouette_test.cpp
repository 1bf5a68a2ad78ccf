// The silhouette term: the rim pairs straddle a sphere's projected outline at the asked offset, the
// object mask follows the level, and on the small simulated rig a model whose property carries no
// information is recovered by the term and not without it.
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
#include "host/align/reprojection.h"
#include "host/align/rim_sample.h"
#include "tests/support/small_sim_align.h"
#include "tests/support/small_sim_json.h"

namespace er {
namespace {

// A UV sphere of radius r about the origin with exact normals.
TriMesh Sphere(float r) {
  TriMesh m;
  const int nu = 128, nv = 64;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
      const Eigen::Vector3f n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      m.vertices.push_back(r * n);
      m.normals.push_back(n);
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = j * nu + i, b = j * nu + (i + 1) % nu, c = a + nu, d = b + nu;
      m.faces.emplace_back(a, c, d);
      m.faces.emplace_back(a, d, b);
    }
  return m;
}

TEST(AlignSilhouette, RimPairsStraddleTheSpheresOutlineAtTheOffset) {
  const float r = 0.1f;
  const TriMesh m = Sphere(r);
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(m, caster).ok());
  const SurfacePool pool(m, *caster, 40000, 3);
  const Intrinsics k{640, 480, 800, 800, 320, 240};
  Pose3 cam_from_world = Pose3::Identity();
  const double z = 1.0;
  cam_from_world.translation() = Vec3(0, 0, z);  // the sphere on the optical axis
  // Its outline is the circle of radius f r / sqrt(z^2 - r^2) about the principal point.
  const double outline = k.fx * r / std::sqrt(z * z - r * r);
  AlignOptions o;
  for (double offset : {1.0, 3.0}) {
    std::mt19937_64 rng(4);
    RimSample rim;
    DrawRimPairs(pool, cam_from_world, k, o, offset, 200, rng, rim);
    ASSERT_EQ(rim.points.size(), 400u) << "offset " << offset;
    for (std::size_t i = 0; i < rim.points.size(); i += 2) {
      ASSERT_EQ(rim.labels[i], 0.0f);
      ASSERT_EQ(rim.labels[i + 1], 1.0f);
      const Eigen::Vector2d in = k.Project(cam_from_world * rim.points[i]);
      const Eigen::Vector2d out = k.Project(cam_from_world * rim.points[i + 1]);
      const double d_in = (in - Eigen::Vector2d(k.cx, k.cy)).norm(), d_out = (out - Eigen::Vector2d(k.cx, k.cy)).norm();
      // Rim points are seen nearly edge-on (|cos| < 0.15), so they lie within a pixel of the outline.
      EXPECT_NEAR(d_in, outline - offset, 1.0) << "offset " << offset;
      EXPECT_NEAR(d_out, outline + offset, 1.0) << "offset " << offset;
      EXPECT_NEAR((out - in).norm(), 2 * offset, 0.1) << "offset " << offset;
    }
  }
}

TEST(AlignSilhouette, MaskImageFollowsTheLevelAndIsEmptyWithoutBackground) {
  RgbImage rgb{4, 1, {0, 0, 0, 30, 30, 30, 200, 200, 200, 255, 255, 255}};
  const AlignImage image(rgb, 1, 0.016);
  float v = 0;
  const AlignImage dark = image.MaskImage();  // the background mask: only black is background
  ASSERT_EQ(dark.width(), 4);
  dark.Sample(0.5, 0.5, &v);
  EXPECT_EQ(v, 0.0f);
  dark.Sample(1.5, 0.5, &v);
  EXPECT_EQ(v, 1.0f);
  const AlignImage cloth = image.MaskImage(0.19);  // a dark cloth (30/255) counts as background
  cloth.Sample(1.5, 0.5, &v);
  EXPECT_EQ(v, 0.0f);
  cloth.Sample(2.5, 0.5, &v);
  EXPECT_EQ(v, 1.0f);
  const AlignImage all_dark(RgbImage{2, 1, {0, 0, 0, 30, 30, 30}}, 1, 0.016);
  EXPECT_EQ(all_dark.MaskImage(0.5).width(), 0);  // nothing above the level: no outline
  const AlignImage no_background(rgb, 1, -1);
  EXPECT_EQ(no_background.MaskImage().width(), 0);
}

TEST(AlignSilhouette, TheDataSetsObjectLevelFillsAnUnsetLevelOnly) {
  Dataset ds;
  ds.dir = "imported";
  ds.capture = {{"import", {{"object_level", 0.3}}}};
  AlignOptions o;
  EXPECT_DOUBLE_EQ(WithDatasetDefaults(ds, o).silhouette_level, 0.3);
  o.silhouette_level = 0.1;  // given on the command line: kept
  EXPECT_DOUBLE_EQ(WithDatasetDefaults(ds, o).silhouette_level, 0.1);
  o.silhouette_level = -1;
  ds.capture = {{"profile", "default"}};  // a rig's own capture records none
  EXPECT_LT(WithDatasetDefaults(ds, o).silhouette_level, 0);
  for (const nlohmann::json& bad : {nlohmann::json("dark"), nlohmann::json(1.5)}) {
    ds.capture = {{"import", {{"object_level", bad}}}};
    try {
      WithDatasetDefaults(ds, o);
      ADD_FAILURE() << "accepted " << bad.dump();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("$.import.object_level"), std::string::npos) << e.what();
    }
  }
}

// The small simulated rig (160x120) at its recorded calibration. The model's only property is a
// constant reflectance, which carries no information: the outline is all there is to align by.
TEST(AlignSilhouette, RecoversAModelWithAnUninformativePropertyOnlyWithTheTerm) {
  RigConfig config;
  ASSERT_TRUE(ParseRigConfig(test::SmallSimRigJson(), config, "small").ok());
  std::shared_ptr<const hal::sim::Scene> scene;
  ASSERT_TRUE(hal::sim::MakeScene(config, scene).ok());
  TriMesh mesh = scene->Mesh();
  mesh.reflectance.assign(mesh.vertices.size(), 0.5f);
  AlignOptions o = test::SmallSimAlignOptions();
  o.use_normal = false;
  o.light_shading = o.light_shadows = false;
  const AlignModel model(mesh, o, "flat");
  const Intrinsics k = config.calibration.camera;
  std::vector<Eigen::Vector3f> verts;
  for (std::size_t i = 0; i < mesh.vertices.size(); i += 3) verts.push_back(mesh.vertices[i]);
  std::mt19937_64 rng(23);
  for (double angle : {30.0, 200.0}) {
    const test::SmallSimFrame frame = test::RenderSmallSimFrame(*scene, config, angle);
    const hal::sim::RenderRequest& r = frame.request;
    const RgbImage& img = frame.image;
    // 4 px at 160x120 is 16 px at the default 640x480.
    const Pose3 start =
        PerturbToRms(verts, r.cam_from_world, k, model.pool().centre(), model.pool().radius(), 4.0, rng);
    AlignOptions on = o, off = o;
    on.silhouette = SilhouetteUse::kOn;
    on.silhouette_weight = 3;
    on.silhouette_offset_px = on.silhouette_min_sigma_px = 0.5;  // 2 px at 640x480
    off.silhouette = SilhouetteUse::kOff;
    ASSERT_TRUE(on.Check().ok());
    AlignImage image_on(img, 1, o.background_level), image_off(img, 1, o.background_level);
    const double e_on =
        RmsReprojectionPx(verts, AlignFrame(model.pool(), image_on, k, start, on, 9).cam_from_world, r.cam_from_world, k);
    const double e_off =
        RmsReprojectionPx(verts, AlignFrame(model.pool(), image_off, k, start, off, 9).cam_from_world, r.cam_from_world, k);
    EXPECT_LT(e_on, 0.5) << "angle " << angle;
    EXPECT_GT(e_off, 1.0) << "angle " << angle;
  }
}

}  // namespace
}  // namespace er
