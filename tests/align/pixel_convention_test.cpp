// The pixel convention every stage shares (common/geometry.h): pixel (x, y) covers [x, x+1) x
// [y, y+1), its centre at x + 0.5, and Intrinsics::Project gives positions in that frame. The
// simulated renderer, the alignment's image sampler and the cells' sampler must all agree with
// it, or the alignment settles a fraction of a pixel off the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "common/image_io.h"
#include "common/raycast/ray_caster.h"
#include "common/rig_config.h"
#include "hal/sim/renderer.h"
#include "hal/sim/scene.h"
#include "host/align/align_stage.h"
#include "host/align/frame_sample.h"
#include "host/align/parzen_mi.h"
#include "host/cells/image_sample.h"
#include "tests/support/small_sim_json.h"

namespace er {
namespace {

class FlatGrey : public hal::sim::SurfaceTexture {
 public:
  Eigen::Vector3f AlbedoAt(int, float, float, const Eigen::Vector3f&) const override {
    return Eigen::Vector3f::Constant(0.5f);
  }
};

double SrgbToLinear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

// A wall facing the camera whose left edge projects to u = 20.25 and top edge to v = 10.75:
// rendered with 8x8 supersampling (sample offsets (s + 0.5) / 8), pixel 20 of a row is 6/8
// covered and pixel 10 of a column 2/8, exactly, when pixel centres sit at integer + 0.5.
struct EdgeImage {
  Intrinsics k{64, 48, 50, 50, 32, 24};
  const double edge_u = 20.25, edge_v = 10.75;
  RgbImage img;

  EdgeImage() {
    const Vec3 corner = k.Unproject(edge_u, edge_v);  // z = 1
    TriMesh mesh;
    const float x0 = static_cast<float>(corner.x()), y0 = static_cast<float>(corner.y());
    mesh.vertices = {{x0, y0, 1}, {x0 + 5, y0, 1}, {x0 + 5, y0 + 5, 1}, {x0, y0 + 5, 1}};
    mesh.faces = {{0, 2, 1}, {0, 3, 2}};
    mesh.normals.assign(4, Eigen::Vector3f(0, 0, -1));
    std::unique_ptr<RayCaster> caster;
    EXPECT_TRUE(RayCaster::Create(mesh, caster).ok());
    const std::vector<Eigen::Vector3f> face_normals(2, Eigen::Vector3f(0, 0, -1));
    FlatGrey texture;
    const std::vector<hal::sim::SceneLight> lights;  // ambient only: a flat value to read coverage from
    const hal::sim::SceneView view{mesh, face_normals, texture, *caster, lights, {1.0, 0.0, 60.0}};
    hal::sim::RenderRequest req;
    req.cam_from_world = Pose3::Identity();
    req.table_from_world = Pose3::Identity();
    req.intrinsics = k;
    req.supersample = 8;
    img.width = k.width;
    img.height = k.height;
    img.data = hal::sim::RenderColourImage(view, req);
  }
  double Linear(int x, int y) const { return SrgbToLinear(img.At(x, y)[1] / 255.0); }
};

TEST(PixelConvention, RendererPutsAnEdgeWhereProjectSays) {
  const EdgeImage e;
  const int row = 30, col = 40;
  const double inside = e.Linear(40, 30);
  ASSERT_GT(inside, 0.05);
  EXPECT_EQ(e.Linear(19, row), 0.0);
  EXPECT_NEAR(e.Linear(21, row), inside, 0.01 * inside);
  // The edge located from the partly covered pixel's coverage, in the +0.5 frame.
  const double u = 21 - e.Linear(20, row) / inside;
  const double v = 11 - e.Linear(col, 10) / inside;
  EXPECT_NEAR(u, e.edge_u, 0.02);
  EXPECT_NEAR(v, e.edge_v, 0.02);
}

TEST(PixelConvention, SamplersReadPixelCentresAtPlusHalf) {
  const EdgeImage e;
  const AlignImage align(e.img, 3);
  const int row = 30;
  for (int x : {19, 20, 21}) {
    float v[3], c[3];
    align.Sample(x + 0.5, row + 0.5, v);
    SampleBilinear(e.img, static_cast<float>(x + 0.5), static_cast<float>(row + 0.5), c);
    EXPECT_NEAR(v[1], e.img.At(x, row)[1] / 255.0, 1e-5) << "AlignImage, pixel " << x;
    EXPECT_NEAR(c[1], e.img.At(x, row)[1], 1e-3) << "SampleBilinear, pixel " << x;
  }
  // Halfway between two centres: the mean of the two pixels.
  float v[3];
  align.Sample(21.0, row + 0.5, v);
  EXPECT_NEAR(v[1], 0.5 * (e.img.At(20, row)[1] + e.img.At(21, row)[1]) / 255.0, 1e-5);
}

// End to end on the default object: lit from the camera (no cast shadow, no lit-rim asymmetry),
// the mutual information at the true pose must peak at zero image shift. A half-pixel mismatch
// anywhere between the renderer, Project and the sampler moves the peak by about 0.5 px.
TEST(PixelConvention, MutualInformationPeaksAtTheTruePoseUnderAHeadlight) {
  RigConfig config;
  config = test::SimRigConfig();
  Intrinsics& c = config.calibration.camera;
  c = {320, 240, c.fx / 2, c.fy / 2, c.cx / 2, c.cy / 2};
  const Pose3 cam_from_table = config.calibration.cam_from_table;
  const Vec3 eye = cam_from_table.inverse().translation();
  ASSERT_FALSE(config.sim.lights.empty());
  config.sim.lights.resize(1);
  config.sim.lights[0].position_table = {eye.x(), eye.y(), eye.z()};
  config.sim.specular = 0;
  std::shared_ptr<const hal::sim::Scene> scene;
  ASSERT_TRUE(hal::sim::MakeScene(config, scene).ok());
  const AlignOptions o;
  const AlignModel model(scene->Mesh(), o, "sim");
  constexpr int kShifts = 9;
  constexpr double kStep = 0.1;
  std::vector<double> mi_x(kShifts, 0.0), mi_y(kShifts, 0.0);
  for (double angle : {0.0, 90.0, 180.0, 270.0}) {
    hal::sim::RenderRequest r;
    r.table_from_world = TableFromWorld(angle);
    r.cam_from_world = cam_from_table * r.table_from_world;
    r.intrinsics = c;
    r.lights_on = {config.sim.lights[0].id};
    r.supersample = 2;
    r.noise_sigma = 0.8;
    r.noise_seed = 5;
    RgbImage rgb;
    rgb.width = c.width;
    rgb.height = c.height;
    rgb.data = scene->RenderColour(r);
    AlignImage img(rgb, 1, o.background_level);
    img.SetSmoothing(0);
    std::mt19937_64 rng(11);
    std::vector<int> ia, ib;
    model.pool().DrawVisible(r.cam_from_world, c, 4, 600, rng, ia, 60000);
    model.pool().DrawVisible(r.cam_from_world, c, 4, 600, rng, ib, 60000);
    const FrameView view{&model.pool(), &img, c};
    const ParzenKernel kernel = MakeKernel(model.pool(), o, ImageSpread(view, r.cam_from_world, o, 1000, rng));
    for (int i = 0; i < kShifts; ++i)
      for (int axis = 0; axis < 2; ++axis) {
        Intrinsics k = c;
        (axis ? k.cy : k.cx) += (i - kShifts / 2) * kStep;
        const FrameView shifted{&model.pool(), &img, k};
        MiSample a, b;
        BuildSample(shifted, ia, r.cam_from_world, o, 0, nullptr, a);
        BuildSample(shifted, ib, r.cam_from_world, o, 0, nullptr, b);
        (axis ? mi_y : mi_x)[i] += ParzenMutualInformation(a, b, kernel) + ParzenMutualInformation(b, a, kernel);
      }
  }
  // The peak of a parabola through the best shift and its neighbours.
  auto peak = [&](const std::vector<double>& m) {
    int best = 1;
    for (int i = 1; i + 1 < kShifts; ++i)
      if (m[i] > m[best]) best = i;
    const double den = m[best - 1] - 2 * m[best] + m[best + 1];
    const double off = den < 0 ? 0.5 * (m[best - 1] - m[best + 1]) / den : 0.0;
    return (best - kShifts / 2 + off) * kStep;
  };
  EXPECT_LT(std::fabs(peak(mi_x)), 0.1) << "MI peaks off the true pose in x";
  EXPECT_LT(std::fabs(peak(mi_y)), 0.1) << "MI peaks off the true pose in y";
}

}  // namespace
}  // namespace er
