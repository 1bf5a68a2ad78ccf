// The table top disc: with lasers off it leaves the object's colour frames as they were when it
// is unlit (sim.table.lit false, sim.json's choice), and what it would change when lit.
#include <cmath>

#include <gtest/gtest.h>

#include "hal/sim/scene.h"
#include "hal/sim/sim_calibration.h"
#include "tests/hal/sim_rig_config.h"

namespace er::hal::sim {
namespace {

// sim.json's default colour frame (640 x 480, light 0, noise, supersampling) at `angle`.
std::vector<std::uint8_t> Frame(const RigConfig& c, double angle) {
  std::shared_ptr<const Scene> scene;
  EXPECT_TRUE(MakeScene(c, scene).ok());
  if (!scene) return {};
  RenderRequest req;
  req.table_from_world = TableFromWorld(angle);
  req.cam_from_world = TrueCamFromTable(c) * req.table_from_world;
  req.intrinsics = TrueCamera(c);
  req.lights_on = {0};
  req.noise_sigma = c.sim.camera_noise_sigma;
  req.noise_seed = 11;
  req.supersample = c.sim.supersample;
  return scene->RenderColour(req);
}

TEST(TableTop, UnlitItLeavesTheColourFramesByteIdenticalAndLitItWouldChangeThem) {
  RigConfig c = test::LoadSimRigConfig();
  std::shared_ptr<const Scene> probe;
  if (MakeScene(c, probe).code() == Code::kUnsupported) GTEST_SKIP() << "built without the renderer";
  ASSERT_GT(c.sim.table.radius_m, 0) << "sim.json has a table top";
  ASSERT_FALSE(c.sim.table.lit);
  RigConfig bare = c;
  bare.sim.table.radius_m = 0;
  RigConfig lit = c;
  lit.sim.table.lit = true;
  for (double angle : {0.0, 135.0}) {
    const std::vector<std::uint8_t> a = Frame(bare, angle), b = Frame(c, angle), l = Frame(lit, angle);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(a == b) << "the unlit disc changed the frame at " << angle << " deg";
    double sum = 0;
    std::size_t changed = 0, big = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const int d = std::abs(int(a[i]) - int(l[i]));
      sum += d;
      changed += d > 3;  // beyond the sensor noise (sigma 0.8)
      big += d > 20;
    }
    std::printf("lit disc at %.0f deg: mean |diff| %.2f (0-255), %.1f%% of samples off by > 3, "
                "%.1f%% by > 20\n",
                angle, sum / a.size(), 100.0 * changed / a.size(), 100.0 * big / a.size());
    EXPECT_GT(changed, a.size() / 20) << "a lit disc shows: the background is no longer black";
  }
}

}  // namespace
}  // namespace er::hal::sim
