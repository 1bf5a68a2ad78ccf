// The reference ball the scale check measures: its mesh against the sphere it stands for, and
// sim.object "sphere" in a scene (its diameter, its offset, the refusal of an offset elsewhere).
#include "hal/sim/sphere_object.h"

#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "hal/sim/scene.h"
#include "tests/support/small_sim_json.h"

namespace er::hal::sim {
namespace {

TEST(SphereObject, MeshLiesOnTheSphereStandingOnTheTable) {
  const double d = 0.04, max_edge = 0.0005;
  const Eigen::Vector2d c(0.003, -0.002);
  const TriMesh m = MakeSphereMesh(d, c, max_edge);
  ASSERT_TRUE(m.Validate("sphere").ok());
  const Eigen::Vector3f centre(0.003f, -0.002f, 0.02f);
  float lo = 1;
  for (const Eigen::Vector3f& v : m.vertices) {
    EXPECT_NEAR((v - centre).norm(), d / 2, 1e-7);
    lo = std::min(lo, v.z());
  }
  // The facets lie inside the sphere by at most max_edge^2 / (8 r) = 1.6 um.
  EXPECT_GE(lo, 0.0f);
  EXPECT_LT(lo, 2e-6f);
  double worst_edge = 0, worst_sag = 0;
  for (const Eigen::Vector3i& f : m.faces) {
    const Eigen::Vector3f a = m.vertices[f[0]], b = m.vertices[f[1]], e = m.vertices[f[2]];
    worst_edge = std::max({worst_edge, double((a - b).norm()), double((b - e).norm()), double((e - a).norm())});
    const Eigen::Vector3f mid = (a + b + e) / 3;
    worst_sag = std::max(worst_sag, d / 2 - (mid - centre).norm());
    // Counter-clockwise seen from outside.
    EXPECT_GT((b - a).cross(e - a).dot(mid - centre), 0);
  }
  EXPECT_LE(worst_edge, max_edge);
  EXPECT_LT(worst_sag, max_edge * max_edge / (8 * d / 2) * 1.5);
}

TEST(SphereObject, SceneTakesItsDiameterAndOffsetFromTheSimSection) {
  RigConfig c = test::SimRigConfig();
  c.sim.object = "sphere";
  c.sim.object_scale = 0.03;
  c.sim.object_offset_mm = {4.0, 1.0};
  std::shared_ptr<const Scene> scene;
  const Status s = MakeScene(c, scene);
  if (s.code() == Code::kUnsupported) GTEST_SKIP() << "built without the renderer";
  ASSERT_TRUE(s.ok()) << s.ToString();
  Eigen::Vector3f lo = scene->Mesh().vertices[0], hi = lo;
  for (const Eigen::Vector3f& v : scene->Mesh().vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  EXPECT_NEAR(0.5 * (lo.x() + hi.x()), 0.004, 1e-5);
  EXPECT_NEAR(0.5 * (lo.y() + hi.y()), 0.001, 1e-5);
  EXPECT_NEAR(hi.z() - lo.z(), 0.03, 1e-5);
  EXPECT_NEAR(scene->Mesh().reflectance[0], kSphereAlbedo, 1e-6);
}

TEST(SphereObject, AnOffsetOnAnotherObjectIsRefused) {
  RigConfig c = test::SimRigConfig();
  c.sim.object_offset_mm = {4.0, 0.0};
  std::shared_ptr<const Scene> scene;
  const Status s = MakeScene(c, scene);
  if (s.code() == Code::kUnsupported) GTEST_SKIP() << "built without the renderer";
  EXPECT_EQ(s.code(), Code::kInvalidArgument);
  EXPECT_NE(s.message().find("sim.object_offset_mm"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace er::hal::sim
