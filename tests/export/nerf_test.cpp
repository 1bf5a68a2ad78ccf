// etex export --format nerf: transforms.json projects the mesh to the same pixels as the COLMAP
// export and as the simulator's own camera, by nerfstudio's conventions written out here
// independently of the exporter; the masks are the object's silhouette in the frames.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "host/export/colmap_model.h"
#include "host/export/export_job.h"
#include "tests/export/export_fixture.h"

namespace er {
namespace {

struct NerfCamera {
  double fl_x, fl_y, cx, cy, k1, k2, k3, p1, p2;
  int w, h;
  Mat4 transform;  // camera-to-world, OpenGL camera axes
};

// nerfstudio: the camera looks down -z with y up; a point's OpenCV-style normalised coordinates
// are (x / -z, -y / -z); OpenCV's distortion with k1, k2, k3, p1, p2; pixel = f * xd + c.
Eigen::Vector2d NerfProject(const NerfCamera& c, const Vec3& p_world) {
  const Eigen::Vector4d q = c.transform.inverse() * Eigen::Vector4d(p_world.x(), p_world.y(), p_world.z(), 1.0);
  const double x = q.x() / -q.z(), y = -q.y() / -q.z();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double xd = x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y;
  return {c.fl_x * xd + c.cx, c.fl_y * yd + c.cy};
}

NerfCamera ReadFrame(const nlohmann::json& top, const nlohmann::json& frame) {
  auto get = [&](const char* key) { return frame.contains(key) ? frame[key] : top.at(key); };
  NerfCamera c{get("fl_x"), get("fl_y"), get("cx"), get("cy"), get("k1"), get("k2"),
               get("k3"), get("p1"), get("p2"), get("w"), get("h"), Mat4::Identity()};
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) c.transform(r, k) = frame["transform_matrix"][r][k].get<double>();
  return c;
}

TEST(NerfExport, ProjectsTheMeshToTheSamePixelsAsColmapAndTheTruth) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  ExportOptions o;
  o.dataset = d.dir;
  o.out = tmp.path() + "/nerf";
  o.format = ExportFormat::kNerf;
  RunExport(o);
  o.out = tmp.path() + "/colmap";
  o.format = ExportFormat::kColmap;
  RunExport(o);

  nlohmann::json j;
  std::ifstream(tmp.path() + "/nerf/transforms.json") >> j;
  EXPECT_EQ(j["camera_model"], "OPENCV");
  const ColmapModel colmap = ReadColmapText(tmp.path() + "/colmap/sparse/0");
  ASSERT_EQ(j["frames"].size(), d.poses.frames.size());
  ASSERT_EQ(colmap.images.size(), d.poses.frames.size());
  const TriMesh& mesh = d.capture->scene->Mesh();
  double worst_colmap = 0, worst_truth = 0;
  std::size_t projected = 0;
  for (std::size_t i = 0; i < d.poses.frames.size(); ++i) {
    const FramePose& truth = d.poses.frames[i];
    const nlohmann::json& frame = j["frames"][i];
    EXPECT_EQ(frame["file_path"], "images/" + std::filesystem::path(truth.file).filename().string());
    const NerfCamera nerf = ReadFrame(j, frame);
    EXPECT_EQ(nerf.w, truth.intrinsics.width);
    const ColmapImage& im = colmap.images[i];
    ASSERT_EQ(im.name, std::filesystem::path(truth.file).filename().string());
    const Intrinsics k = ColmapIntrinsics(*colmap.Camera(im.camera_id));
    for (std::size_t v = 0; v < mesh.vertices.size(); v += 7) {
      const Vec3 p = mesh.vertices[v].cast<double>();
      const Eigen::Vector2d a = NerfProject(nerf, p);
      const Eigen::Vector2d b = k.Project(im.cam_from_world * p);
      const Eigen::Vector2d t = truth.intrinsics.Project(truth.cam_from_world * p);
      worst_colmap = std::max(worst_colmap, (a - b).norm());
      worst_truth = std::max(worst_truth, (a - t).norm());
      ++projected;
    }
  }
  EXPECT_GT(projected, 1000u);
  EXPECT_LT(worst_colmap, 1e-6);
  EXPECT_LT(worst_truth, 1e-6);
  std::printf("nerf vs colmap: worst %.3g px, nerf vs truth: worst %.3g px over %zu projections\n", worst_colmap,
              worst_truth, projected);
}

// The masks are the object's silhouette: against the frames (the object on black), the
// fraction of pixels that disagree is the anti-aliased rim's, a few percent of the object.
TEST(NerfExport, MasksAreTheObjectsSilhouette) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  ExportOptions o;
  o.dataset = d.dir;
  o.out = tmp.path() + "/nerf";
  o.format = ExportFormat::kNerf;
  RunExport(o);
  nlohmann::json j;
  std::ifstream(tmp.path() + "/nerf/transforms.json") >> j;
  double worst = 0;
  for (std::size_t i = 0; i < d.poses.frames.size(); ++i) {
    const std::string path = tmp.path() + "/nerf/" + j["frames"][i]["mask_path"].get<std::string>();
    const cv::Mat mask = cv::imread(path, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(mask.empty()) << path;
    ASSERT_EQ(mask.channels(), 1) << "nerfstudio reads one-channel masks";
    const RgbImage& img = d.capture->images[i];
    ASSERT_EQ(mask.cols, img.width);
    std::size_t object = 0, disagree = 0, in_mask = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const std::uint8_t* p = img.At(x, y);
        const bool lit = std::max({p[0], p[1], p[2]}) > 20;
        const std::uint8_t m = mask.at<std::uint8_t>(y, x);
        ASSERT_TRUE(m == 0 || m == 255);
        object += lit;
        in_mask += m == 255;
        disagree += lit != (m == 255);
      }
    EXPECT_GT(in_mask, 500u) << path;
    const double fraction = static_cast<double>(disagree) / static_cast<double>(object);
    EXPECT_LT(fraction, 0.08) << path;
    worst = std::max(worst, fraction);
  }
  std::printf("masks against the frames' object pixels: at worst %.2f %% of them differ\n", 100 * worst);
}

}  // namespace
}  // namespace er
