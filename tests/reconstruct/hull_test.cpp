// The visual hull on analytic silhouettes of a union of spheres (exact poses, known surface),
// end to end through a dataset folder, and the silhouette cleaning.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <unistd.h>

#include "common/image_io.h"
#include "common/poses.h"
#include "host/hull/hull.h"
#include "host/hull/project_mesh.h"
#include "tests/reconstruct/synthetic_scan.h"

namespace er {
namespace {

namespace fs = std::filesystem;
using test::Sphere;

constexpr double kPi = 3.14159265358979323846;

// A camera on a ring at `elev_deg` looking at the origin.
Pose3 RingCamera(double az_deg, double elev_deg, double dist) {
  const double a = az_deg * kPi / 180, e = elev_deg * kPi / 180;
  const Vec3 eye(dist * std::cos(e) * std::cos(a), dist * std::cos(e) * std::sin(a), dist * std::sin(e));
  return LookAt(eye, Vec3::Zero(), Vec3::UnitZ());
}

// Exact silhouette: the ray through a pixel centre hits a sphere. Object white on black.
RgbImage Render(const std::vector<Sphere>& obj, const Pose3& cam_from_world, const Intrinsics& k) {
  RgbImage img;
  img.width = k.width;
  img.height = k.height;
  img.data.assign(std::size_t(k.width) * k.height * 3, 0);
  const Pose3 world_from_cam = cam_from_world.inverse();
  const Vec3 o = world_from_cam.translation();
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const Vec3 d = (world_from_cam.linear() * k.Unproject(x + 0.5, y + 0.5)).normalized();
      bool hit = false;
      for (const Sphere& s : obj) {
        const Vec3 oc = o - s.c;
        const double b = oc.dot(d), c = oc.squaredNorm() - s.r * s.r;
        if (b * b - c >= 0 && -b + std::sqrt(b * b - c) > 0) hit = true;
      }
      if (hit) std::fill(img.At(x, y), img.At(x, y) + 3, std::uint8_t(200));
    }
  return img;
}

// Points on the union's surface (on a sphere, inside no other).
std::vector<Eigen::Vector3f> SurfacePoints(const std::vector<Sphere>& obj, int per_sphere) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3f> out;
  for (const Sphere& s : obj)
    for (int i = 0; i < per_sphere; ++i) {
      const Vec3 p = s.c + s.r * Vec3(g(rng), g(rng), g(rng)).normalized();
      bool buried = false;
      for (const Sphere& o : obj) buried |= &o != &s && (p - o.c).norm() < o.r;
      if (!buried) out.push_back(p.cast<float>());
    }
  return out;
}

class HullTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("er_hull_test_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    fs::create_directories(dir_ + "/colour");
    k_.width = 160;
    k_.height = 120;
    k_.fx = k_.fy = 220;
    k_.cx = 80;
    k_.cy = 60;
    PosesFile poses;
    int seq = 1;
    // A ring of 12 at 20 degrees and 4 from higher up, as a turntable rig with two cameras sees.
    std::vector<std::pair<double, double>> at;
    for (int i = 0; i < 12; ++i) at.push_back({30.0 * i, 20.0});
    for (int i = 0; i < 4; ++i) at.push_back({45.0 + 90.0 * i, 60.0});
    for (auto [az, el] : at) {
      FramePose f;
      f.seq = seq;
      char name[32];
      std::snprintf(name, sizeof name, "colour/%06d.png", seq++);
      f.file = name;
      f.light_id = 0;
      f.table_angle_deg = az;
      f.cam_from_world = RingCamera(az, el, 0.4);
      f.intrinsics = k_;
      ASSERT_TRUE(WritePng(dir_ + "/" + f.file, Render(test::LumpyObject(), f.cam_from_world, k_)).ok());
      poses.frames.push_back(f);
    }
    ASSERT_TRUE(WritePoses(dir_ + "/poses.json", poses).ok());
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string dir_;
  Intrinsics k_;
};

TEST_F(HullTest, ContainsTheTrueSurfaceAndMatchesEverySilhouette) {
  HullOptions o;
  o.poses = dir_ + "/poses.json";
  o.voxels = 64;
  o.silhouette.dilate_px = 0;  // exact silhouettes: nothing to clean
  o.silhouette.erode_px = 0;
  o.silhouette.min_blob_px = 0;
  o.surface.triangles = 3000;
  const HullResult r = BuildHull(dir_, o);
  const std::vector<Eigen::Vector3f> truth = SurfacePoints(test::LumpyObject(), 400);
  const double inside = FractionInsideOrNear(r.mesh, truth, r.voxel);
  const double strict = FractionInsideOrNear(r.mesh, truth, 0.0);
  std::printf("lumpy hull: %d^3 voxels of %.2f mm, %zu triangles, IoU mean %.4f min %.4f, true surface "
              "inside or within a voxel %.4f (inside %.4f), %.2f s\n",
              r.grid, r.voxel * 1e3, r.mesh.faces.size(), r.mean_iou, r.min_iou, inside, strict, r.seconds);
  EXPECT_GE(inside, 0.995);
  EXPECT_GE(r.min_iou, 0.93);
  EXPECT_GE(r.mean_iou, 0.95);
  EXPECT_EQ(r.views.size(), 16u);
  // Not a blob: the hull is no fatter than the views allow (its vertices stay near the object).
  std::vector<Eigen::Vector3f> hull_pts = r.mesh.vertices;
  int near = 0;
  for (const auto& p : hull_pts) {
    double d = 1e9;
    for (const Sphere& s : test::LumpyObject()) d = std::min(d, (p.cast<double>() - s.c).norm() - s.r);
    near += d < 0.006;
  }
  EXPECT_GE(double(near) / hull_pts.size(), 0.9);
  // Outward normals: the hull's projected silhouette is filled, and its volume positive.
  double vol = 0;
  for (const auto& f : r.mesh.faces)
    vol += r.mesh.vertices[f(0)].cast<double>().dot(
               r.mesh.vertices[f(1)].cast<double>().cross(r.mesh.vertices[f(2)].cast<double>())) / 6;
  EXPECT_GT(vol, 0);
  EXPECT_EQ(r.mesh.normals.size(), r.mesh.vertices.size());
}

TEST_F(HullTest, WrongPosesDoNotMatchTheSilhouettes) {
  // Every camera turned 4 degrees about the object: the hull shrinks and its projections disagree.
  PosesFile p;
  ASSERT_TRUE(ReadPoses(dir_ + "/poses.json", p).ok());
  for (FramePose& f : p.frames) f.cam_from_world = f.cam_from_world * PoseFromRotVec(Vec3(0, 0, (f.seq % 2 ? 4 : -4) * kPi / 180), Vec3::Zero());
  ASSERT_TRUE(WritePoses(dir_ + "/bad.json", p).ok());
  HullOptions o;
  o.poses = dir_ + "/bad.json";
  o.voxels = 48;
  o.silhouette.dilate_px = o.silhouette.erode_px = o.silhouette.min_blob_px = 0;
  const HullResult r = BuildHull(dir_, o);
  EXPECT_LT(r.min_iou, 0.9);
}

TEST_F(HullTest, MissingPosesFileIsNamed) {
  HullOptions o;
  o.poses = dir_ + "/nope.json";
  try {
    BuildHull(dir_, o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nope.json"), std::string::npos) << e.what();
  }
}

TEST(SilhouetteTest, ClosingFillsDarkSpotsAndDropsSpecks) {
  RgbImage img;
  img.width = 80;
  img.height = 60;
  img.data.assign(80 * 60 * 3, 10);
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 80; ++x) {
      const double r = std::hypot(x + 0.5 - 40, y + 0.5 - 30);
      std::uint8_t v = r < 20 ? 180 : 10;
      if (std::hypot(x + 0.5 - 44, y + 0.5 - 30) < 3) v = 20;  // a shadow on the object
      if (x >= 2 && x < 5 && y >= 2 && y < 5) v = 250;           // a 9-pixel speck
      std::fill(img.At(x, y), img.At(x, y) + 3, v);
    }
  SilhouetteOptions o;
  o.dilate_px = 4;
  o.erode_px = 4;
  o.min_blob_px = 20;
  const Mask m = ExtractSilhouette(img, o);
  EXPECT_EQ(m.At(44, 30), 1);  // shadow closed
  EXPECT_EQ(m.At(3, 3), 0);    // speck gone
  EXPECT_EQ(m.At(40, 30), 1);
  EXPECT_EQ(m.At(70, 30), 0);
  const double area = double(m.Count());
  EXPECT_NEAR(area, kPi * 400, 0.05 * kPi * 400);
  o.threshold = 1.5;
  EXPECT_FALSE(o.Check().ok());
}

}  // namespace
}  // namespace er
