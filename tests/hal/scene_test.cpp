// The virtual scene against its own ground truth: the mesh's shape, the rendered silhouette
// against the projected mesh, shading that follows angle, lights and highlights, and range
// scans against the true surface and texture.
#include "hal/sim/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <utility>

#include "common/rig_config.h"
#include "tests/support/small_sim_json.h"

namespace er::hal::sim {
namespace {

RigConfig SmallConfig(int width = 160, int height = 120) {
  RigConfig c;
  c = test::SimRigConfig();
  Intrinsics& k = c.calibration.camera;
  const double f = static_cast<double>(width) / k.width;
  k = {width, height, k.fx * f, k.fy * f, k.cx * f, k.cy * f};
  c.camera.width = width;
  c.camera.height = height;
  return c;
}

std::shared_ptr<const Scene> BuildScene(const RigConfig& c) {
  std::shared_ptr<const Scene> scene;
  const Status s = MakeScene(c, scene);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return scene;
}

RenderRequest Request(const RigConfig& c, double angle_deg, std::vector<int> lights = {0}) {
  RenderRequest r;
  r.table_from_world = TableFromWorld(angle_deg);
  r.cam_from_world = c.calibration.cam_from_table * r.table_from_world;
  r.intrinsics = c.calibration.camera;
  r.lights_on = std::move(lights);
  r.supersample = 1;
  return r;
}

double MeanAbsDiff(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(int(a[i]) - int(b[i]));
  return s / a.size();
}

double Mean(const std::vector<std::uint8_t>& a) {
  return std::accumulate(a.begin(), a.end(), 0.0) / a.size();
}

bool NonBlack(const std::vector<std::uint8_t>& img, std::size_t pix) {
  return img[3 * pix] || img[3 * pix + 1] || img[3 * pix + 2];
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5), with the
// barycentrics of b and c.
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c, double& v, double& w) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return v = 0, w = 0, a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return v = 1, w = 0, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    v = d1 / (d1 - d3), w = 0;
    return a + v * ab;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return v = 0, w = 1, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    v = 0, w = d2 / (d2 - d6);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    w = (d4 - d3) / ((d4 - d3) + (d5 - d6)), v = 1 - w;
    return b + w * (c - b);
  }
  const double denom = 1 / (va + vb + vc);
  v = vb * denom, w = vc * denom;
  return a + ab * v + ac * w;
}

// Brute force over every triangle: distance to the mesh and the true reflectance there.
std::pair<double, double> NearestOnMesh(const TriMesh& m, const Eigen::Vector3d& p) {
  double best = 1e9, refl = 0;
  for (const auto& f : m.faces) {
    const Eigen::Vector3d a = m.vertices[f[0]].cast<double>(), b = m.vertices[f[1]].cast<double>(),
                          c = m.vertices[f[2]].cast<double>();
    // Cheap reject: p farther from a than the best plus the triangle's size.
    const double reach = std::max((b - a).norm(), (c - a).norm());
    if ((p - a).norm() - reach > best) continue;
    double v, w;
    const double d = (ClosestOnTriangle(p, a, b, c, v, w) - p).norm();
    if (d < best) {
      best = d;
      refl = (1 - v - w) * m.reflectance[f[0]] + v * m.reflectance[f[1]] + w * m.reflectance[f[2]];
    }
  }
  return {best, refl};
}

double Pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / x.size();
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / y.size();
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

// Skips (rather than fails) in a build configured without the renderer.
class SceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::shared_ptr<const Scene> scene;
    if (MakeScene(SmallConfig(), scene).code() == Code::kUnsupported) GTEST_SKIP() << "built without Embree";
  }
};

TEST_F(SceneTest, DefaultObjectIsAClosedCatSizedSurfaceWithAHandle) {
  const auto scene = BuildScene(SmallConfig());
  ASSERT_TRUE(scene);
  const TriMesh& m = scene->Mesh();
  ASSERT_TRUE(m.Validate("default object").ok());
  EXPECT_GE(m.faces.size(), 20000u);
  EXPECT_LE(m.faces.size(), 60000u);
  ASSERT_EQ(m.normals.size(), m.vertices.size());
  ASSERT_EQ(m.reflectance.size(), m.vertices.size());

  Eigen::Vector3f lo = m.vertices[0], hi = m.vertices[0];
  for (const auto& p : m.vertices) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  EXPECT_NEAR(lo.z(), 0.0, 1e-4);          // stands on the table top
  EXPECT_GE(hi.z(), 0.18);
  EXPECT_LE(hi.z(), 0.21);
  EXPECT_LT(std::abs(lo.x() + hi.x()), 0.02);  // on the table axis
  EXPECT_LT(std::abs(lo.y() + hi.y()) / 2, 0.04);

  // Watertight and consistently oriented: every directed edge once, its reverse once.
  std::map<std::pair<int, int>, int> directed;
  double volume6 = 0;
  for (const auto& f : m.faces) {
    for (int e = 0; e < 3; ++e) ++directed[{f[e], f[(e + 1) % 3]}];
    volume6 += m.vertices[f[0]].cast<double>().dot(
        m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>()));
  }
  int bad = 0;
  for (const auto& [edge, n] : directed) bad += n != 1 || !directed.count({edge.second, edge.first});
  EXPECT_EQ(bad, 0);
  EXPECT_GT(volume6, 0);  // faces counter-clockwise seen from outside
  // Genus 1 (the tail's loop): V - E + F = 0 for a closed surface with one handle.
  const long long euler = static_cast<long long>(m.vertices.size()) - static_cast<long long>(directed.size() / 2) +
                          static_cast<long long>(m.faces.size());
  EXPECT_EQ(euler, 0);

  // The paint varies: reflectance spans dark and light.
  const auto [rmin, rmax] = std::minmax_element(m.reflectance.begin(), m.reflectance.end());
  EXPECT_LT(*rmin, 0.1f);
  EXPECT_GT(*rmax, 0.6f);
}

TEST_F(SceneTest, SilhouetteMatchesTheProjectedMesh) {
  const RigConfig c = SmallConfig();
  const auto scene = BuildScene(c);
  ASSERT_TRUE(scene);
  for (double angle : {0.0, 35.0, 200.0}) {
    const RenderRequest req = Request(c, angle);
    const auto img = scene->RenderColour(req);
    const Intrinsics& k = req.intrinsics;
    ASSERT_EQ(img.size(), static_cast<std::size_t>(k.width * k.height * 3));
    double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
    for (const auto& p : scene->Mesh().vertices) {
      const Eigen::Vector2d uv = k.Project(req.cam_from_world * p.cast<double>());
      umin = std::min(umin, uv.x()), umax = std::max(umax, uv.x());
      vmin = std::min(vmin, uv.y()), vmax = std::max(vmax, uv.y());
    }
    int xmin = k.width, xmax = -1, ymin = k.height, ymax = -1, covered = 0;
    for (int y = 0; y < k.height; ++y)
      for (int x = 0; x < k.width; ++x)
        if (NonBlack(img, static_cast<std::size_t>(y) * k.width + x)) {
          ++covered;
          xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
        }
    // A pixel is lit when its centre ray hits: the pixel box [x, x+1) holds the extreme vertex.
    EXPECT_NEAR(xmin, umin, 1.0) << angle;
    EXPECT_NEAR(xmax + 1, umax, 1.0) << angle;
    EXPECT_NEAR(ymin, vmin, 1.0) << angle;
    EXPECT_NEAR(ymax + 1, vmax, 1.0) << angle;
    const double fraction = static_cast<double>(covered) / (k.width * k.height);
    EXPECT_GT(fraction, 0.10) << angle;
    EXPECT_LT(fraction, 0.60) << angle;
  }
}

TEST_F(SceneTest, ImageFollowsTheTableAngleAndTheLights) {
  const RigConfig c = SmallConfig();
  const auto scene = BuildScene(c);
  ASSERT_TRUE(scene);
  const auto at0 = scene->RenderColour(Request(c, 0));
  const auto at0_again = scene->RenderColour(Request(c, 0));
  const auto at40 = scene->RenderColour(Request(c, 40));
  EXPECT_EQ(MeanAbsDiff(at0, at0_again), 0.0);  // deterministic
  EXPECT_GT(MeanAbsDiff(at0, at40), 3.0);

  const auto dark = scene->RenderColour(Request(c, 0, {}));
  const auto one = scene->RenderColour(Request(c, 0, {1}));
  const auto both = scene->RenderColour(Request(c, 0, {0, 1}));
  EXPECT_GT(Mean(at0), Mean(dark) + 2);
  EXPECT_GT(Mean(one), Mean(dark) + 2);
  EXPECT_GT(Mean(both), Mean(at0) + 1);
  EXPECT_GT(Mean(both), Mean(one) + 1);
  EXPECT_GT(MeanAbsDiff(at0, one), 3.0);  // the lights come from different sides

  // Sensor noise: same seed same image, the mean level kept, about sigma per pixel.
  RenderRequest noisy = Request(c, 0);
  noisy.noise_sigma = 3.0;
  noisy.noise_seed = 5;
  const auto n1 = scene->RenderColour(noisy), n2 = scene->RenderColour(noisy);
  EXPECT_EQ(MeanAbsDiff(n1, n2), 0.0);
  noisy.noise_seed = 6;
  const auto n3 = scene->RenderColour(noisy);
  // Where nothing clips, |a - b| of two N(0, s^2) draws averages 2 s / sqrt(pi).
  double diff = 0;
  int samples = 0;
  for (std::size_t i = 0; i < at0.size(); ++i)
    if (at0[i] >= 12 && at0[i] <= 243) diff += std::abs(int(n1[i]) - int(n3[i])), ++samples;
  ASSERT_GT(samples, 1000);
  EXPECT_NEAR(diff / samples, 2 * 3.0 / std::sqrt(M_PI), 0.3);

  // Exposure and white balance scale the channels.
  RenderRequest warm = Request(c, 0);
  warm.white_balance = {1.5, 1.0, 0.5};
  const auto w = scene->RenderColour(warm);
  double r_gain = 0, b_gain = 0;
  for (std::size_t i = 0; i < w.size(); i += 3) r_gain += int(w[i]) - int(at0[i]), b_gain += int(w[i + 2]) - int(at0[i + 2]);
  EXPECT_GT(r_gain, 0);
  EXPECT_LT(b_gain, 0);
}

TEST_F(SceneTest, SpecularHighlightMovesWithTheAngle) {
  RigConfig glossy = SmallConfig();
  glossy.sim.specular = 0.8;
  RigConfig matte = glossy;
  matte.sim.specular = 0.0;
  const auto g = BuildScene(glossy), m = BuildScene(matte);
  ASSERT_TRUE(g && m);
  // The specular image alone: glossy minus matte, each pixel's largest channel difference.
  auto peak = [&](double angle) {
    const auto a = g->RenderColour(Request(glossy, angle)), b = m->RenderColour(Request(matte, angle));
    int best = -1;
    std::size_t where = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (int(a[i]) - int(b[i]) > best) best = int(a[i]) - int(b[i]), where = i / 3;
    EXPECT_GT(best, 40) << "no highlight at " << angle;
    return std::pair<int, int>(static_cast<int>(where % glossy.camera.width),
                               static_cast<int>(where / glossy.camera.width));
  };
  const auto p0 = peak(0), p1 = peak(25), p2 = peak(60);
  auto dist = [](std::pair<int, int> a, std::pair<int, int> b) { return std::hypot(a.first - b.first, a.second - b.second); };
  EXPECT_GT(dist(p0, p1) + dist(p1, p2), 4.0);
  EXPECT_GT(std::max({dist(p0, p1), dist(p1, p2), dist(p0, p2)}), 3.0);
}

TEST_F(SceneTest, RangeScanLiesOnTheMeshWithinTheNoiseAndCarriesTheTexture) {
  RigConfig c = SmallConfig();
  c.sim.range_noise_m = 0.0005;
  const auto scene = BuildScene(c);
  ASSERT_TRUE(scene);
  const double angle = 20;
  const Pose3 scanner_from_world = c.calibration.scanner_from_table * TableFromWorld(angle);
  const RangeScan scan = scene->ScanRange(scanner_from_world, c.calibration.scanner, c.sim.range_noise_m, 3);
  ASSERT_EQ(scan.rows, c.calibration.scanner.height);
  ASSERT_EQ(scan.cols, c.calibration.scanner.width);
  const std::size_t valid = scan.ValidCount();
  EXPECT_GT(valid, static_cast<std::size_t>(scan.rows * scan.cols / 20));

  // Deterministic per seed; another seed moves points along their rays only.
  const RangeScan again = scene->ScanRange(scanner_from_world, c.calibration.scanner, c.sim.range_noise_m, 3);
  const RangeScan other = scene->ScanRange(scanner_from_world, c.calibration.scanner, c.sim.range_noise_m, 4);
  ASSERT_EQ(again.valid, scan.valid);
  ASSERT_EQ(other.valid, scan.valid);

  const Pose3 world_from_scanner = scanner_from_world.inverse();
  std::vector<double> measured, truth;
  double sum_sq_z = 0;  // noise normalised by its sigma, along the ray
  int n = 0, moved = 0;
  const std::size_t stride = std::max<std::size_t>(1, valid / 250);
  std::size_t seen = 0;
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    if (!scan.valid[i]) continue;
    ASSERT_EQ(scan.points[i], again.points[i]);
    const Eigen::Vector3d p = scan.points[i].cast<double>(), q = other.points[i].cast<double>();
    EXPECT_LT(p.normalized().cross(q.normalized()).norm(), 1e-5);
    moved += (p - q).norm() > 1e-7;
    if (seen++ % stride) continue;
    const double range = p.norm();
    const double sigma = c.sim.range_noise_m * range * range;
    const auto [d, refl] = NearestOnMesh(scene->Mesh(), world_from_scanner * p);
    EXPECT_LT(d, 4.5 * sigma + 1e-5) << "point " << i << " at range " << range;
    sum_sq_z += (d / sigma) * (d / sigma);
    ++n;
    measured.push_back(scan.reflectance[i]);
    truth.push_back(refl);
  }
  ASSERT_GT(n, 100);
  EXPECT_GT(moved, static_cast<int>(valid) / 2);
  // The perpendicular part of unit noise along the ray: RMS below 1 but clearly there.
  const double rms_z = std::sqrt(sum_sq_z / n);
  EXPECT_LT(rms_z, 1.2);
  EXPECT_GT(rms_z, 0.2);
  EXPECT_GT(Pearson(measured, truth), 0.85);
}

TEST_F(SceneTest, LoadsAnObjWithItsTexture) {
  const std::string dir = ER_SHARED_DATA_DIR "/spot";
  if (!std::filesystem::exists(dir + "/spot_triangulated.obj")) GTEST_SKIP() << "no " << dir;
  RigConfig c = SmallConfig();
  c.sim.object = dir + "/spot_triangulated.obj";
  c.sim.texture = dir + "/spot_texture.png";
  c.sim.object_scale = 0.11;
  const auto scene = BuildScene(c);
  ASSERT_TRUE(scene);
  const TriMesh& m = scene->Mesh();
  EXPECT_EQ(m.faces.size(), 5856u);
  ASSERT_TRUE(m.Validate("spot").ok());
  Eigen::Vector3f lo = m.vertices[0], hi = m.vertices[0];
  for (const auto& p : m.vertices) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  // Spot's +y (its height in the file, -0.737 .. 0.954) became +z.
  EXPECT_NEAR(lo.z(), 0.0, 1e-6);
  EXPECT_NEAR(hi.z(), 0.11 * (0.953646 + 0.736784), 2e-4);
  EXPECT_NEAR(lo.x() + hi.x(), 0.0, 1e-5);
  EXPECT_NEAR(lo.y() + hi.y(), 0.0, 1e-5);
  // The texture reaches the vertices and the image: several distinct colours.
  const auto [rmin, rmax] = std::minmax_element(m.reflectance.begin(), m.reflectance.end());
  EXPECT_GT(*rmax - *rmin, 0.3f);
  const auto img = scene->RenderColour(Request(c, 30));
  int lit = 0, reddish = 0, bluish = 0;
  for (std::size_t i = 0; i < img.size(); i += 3) {
    if (!(img[i] || img[i + 1] || img[i + 2])) continue;
    ++lit;
    reddish += img[i] > img[i + 2] + 20;
    bluish += img[i + 2] > img[i] + 20;
  }
  EXPECT_GT(lit, 160 * 120 / 20);
  EXPECT_GT(reddish + bluish, lit / 20);
}

TEST_F(SceneTest, MissingObjIsNotFound) {
  RigConfig c = SmallConfig();
  c.sim.object = "/nonexistent/object.obj";
  std::shared_ptr<const Scene> scene;
  const Status s = MakeScene(c, scene);
  EXPECT_EQ(s.code(), Code::kNotFound) << s.ToString();
  EXPECT_NE(s.message().find("object.obj"), std::string::npos);
}

// The full-size frame the demo renders (640x480, 2x2 supersampling, one light): its silhouette
// too, and how long it takes (printed, not asserted: the machine is shared).
TEST_F(SceneTest, FullSizeFrame) {
  RigConfig c = SmallConfig(640, 480);
  const auto scene = BuildScene(c);
  ASSERT_TRUE(scene);
  RenderRequest req = Request(c, 10);
  req.supersample = 2;
  const auto t0 = std::chrono::steady_clock::now();
  const auto img = scene->RenderColour(req);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("render 640x480 supersample 2, 1 light: %.0f ms\n", ms);
  RecordProperty("render_ms", static_cast<int>(ms));
  int covered = 0;
  for (std::size_t i = 0; i < img.size() / 3; ++i) covered += NonBlack(img, i);
  const double fraction = covered / (640.0 * 480.0);
  EXPECT_GT(fraction, 0.10);
  EXPECT_LT(fraction, 0.60);
}

}  // namespace
}  // namespace er::hal::sim
