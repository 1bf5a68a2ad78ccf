// etex export --format gltf|stl|obj: each file read back by a reader that is not ours (the
// Khronos glTF validator, Open3D for STL and OBJ) with the mesh's size, in the format's unit,
// and the baked texture showing the captured frame at its angle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include <open3d/io/TriangleMeshIO.h>

#include "common/raycast/ray_caster.h"
#include "host/eigen/model_file.h"
#include "host/export/export_job.h"
#include "host/synth/render_view.h"
#include "tests/export/export_fixture.h"

namespace er {
namespace {

nlohmann::json Export(ExportFormat f, const std::string& out, double angle = 0, int texture_px = 1024) {
  const test::ExportDataset& d = test::SmallExportDataset(f == ExportFormat::kGltf || f == ExportFormat::kObj);
  ExportOptions o;
  o.dataset = d.dir;
  o.format = f;
  o.out = out;
  o.bake.angle_deg = angle;
  o.bake.size = texture_px;
  o.bake.threads = 2;
  return RunExport(o);
}

Eigen::Vector3d Extent(const TriMesh& m) {
  Eigen::Vector3f lo = m.vertices[0], hi = m.vertices[0];
  for (const Eigen::Vector3f& v : m.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  return (hi - lo).cast<double>();
}

TEST(StlExport, Open3dReadsItInMillimetres) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  Export(ExportFormat::kStl, tmp.path());
  open3d::geometry::TriangleMesh back;
  ASSERT_TRUE(open3d::io::ReadTriangleMesh(tmp.path() + "/mesh.stl", back));
  const TriMesh& mesh = d.capture->scene->Mesh();
  EXPECT_EQ(back.triangles_.size(), mesh.faces.size());
  const Eigen::Vector3d want = Extent(mesh) * kMillimetresPerWorldUnit;
  const Eigen::Vector3d got = back.GetMaxBound() - back.GetMinBound();
  EXPECT_LT((got - want).norm(), 1e-3) << got.transpose() << " mm against " << want.transpose();
  EXPECT_GT(want.minCoeff(), 10.0);  // the object is centimetres, so millimetres are in the tens
  EXPECT_EQ(std::filesystem::file_size(tmp.path() + "/mesh.stl"), 84 + 50 * mesh.faces.size());
}

TEST(ObjExport, Open3dReadsItWithItsTexture) {
  const test::ExportDataset& d = test::SmallExportDataset(true);
  test::TempFolder tmp;
  Export(ExportFormat::kObj, tmp.path());
  open3d::geometry::TriangleMesh back;
  open3d::io::ReadTriangleMeshOptions ro;
  ASSERT_TRUE(open3d::io::ReadTriangleMesh(tmp.path() + "/mesh.obj", back, ro));
  const TriMesh& mesh = d.capture->scene->Mesh();
  // Open3D gives every corner with its own texture coordinates its own vertex.
  ASSERT_EQ(back.triangles_.size(), mesh.faces.size());
  EXPECT_EQ(back.triangle_uvs_.size(), 3 * mesh.faces.size());
  int textures_1024 = 0;
  for (const auto& t : back.textures_) textures_1024 += t.width_ == 1024 && t.height_ == 1024;
  EXPECT_EQ(textures_1024, 1) << back.textures_.size() << " textures";
  const Eigen::Vector3d want = Extent(mesh) * kMillimetresPerWorldUnit;
  EXPECT_LT(((back.GetMaxBound() - back.GetMinBound()) - want).norm(), 1e-2);
  double worst = 0;
  for (std::size_t t = 0; t < mesh.faces.size(); ++t)
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, (back.vertices_[back.triangles_[t][k]] -
                               mesh.vertices[mesh.faces[t][k]].cast<double>() * kMillimetresPerWorldUnit).norm());
  EXPECT_LT(worst, 1e-3);  // mm: the file's 6 decimals
}

// The glb's own structure, for the checks the validator does not make: the counts and the
// reflectance attribute.
nlohmann::json GlbJson(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_GE(b.size(), 20u);
  std::uint32_t magic = 0, length = 0, json_len = 0;
  std::memcpy(&magic, b.data(), 4);
  std::memcpy(&length, b.data() + 8, 4);
  std::memcpy(&json_len, b.data() + 12, 4);
  EXPECT_EQ(magic, 0x46546C67u);
  EXPECT_EQ(length, b.size());
  return nlohmann::json::parse(std::string(b.data() + 20, json_len));
}

TEST(GltfExport, TheKhronosValidatorFindsNoError) {
  const std::string validator = std::string(ER_SOURCE_DIR) + "/tools/gltf-validator";
  ASSERT_TRUE(test::HaveTool("node")) << "node is not installed (scripts/deps installs it)";
  ASSERT_TRUE(std::filesystem::exists(validator + "/node_modules/gltf-validator"))
      << "the glTF validator is not installed (scripts/deps runs npm ci in tools/gltf-validator)";
  const test::ExportDataset& d = test::SmallExportDataset(true);
  test::TempFolder tmp;
  Export(ExportFormat::kGltf, tmp.path(), 45.0);
  std::string out;
  const int rc = test::RunCommand("node " + validator + "/validate.mjs " + tmp.path() + "/mesh.glb", out);
  ASSERT_NE(out.find('{'), std::string::npos) << "no report from the validator: " << out;
  nlohmann::json report = nlohmann::json::parse(out.substr(out.find('{')), nullptr, false);
  ASSERT_FALSE(report.is_discarded()) << out;
  EXPECT_EQ(rc, 0) << out;
  EXPECT_EQ(report["issues"]["numErrors"].get<int>(), 0) << report["issues"].dump(1);
  std::printf("gltf-validator: %d errors, %d warnings, %d infos, %d hints\n", report["issues"]["numErrors"].get<int>(),
              report["issues"]["numWarnings"].get<int>(), report["issues"]["numInfos"].get<int>(),
              report["issues"]["numHints"].get<int>());
  const nlohmann::json j = GlbJson(tmp.path() + "/mesh.glb");
  const TriMesh& mesh = d.capture->scene->Mesh();
  const nlohmann::json& attributes = j["meshes"][0]["primitives"][0]["attributes"];
  ASSERT_TRUE(attributes.contains("_REFLECTANCE"));
  EXPECT_EQ(j["accessors"][attributes["POSITION"].get<int>()]["count"].get<std::size_t>(), 3 * mesh.faces.size());
  EXPECT_EQ(report["info"]["totalTriangleCount"].get<std::size_t>(), mesh.faces.size());
}

// At a captured angle the baked texture holds what that frame saw. Per pixel of the frame whose
// centre's ray meets the mesh (off the silhouette's rim), the texture at that point of that
// triangle against the model's own synthesis of the frame (etex synth --frame: the same cells,
// drawn per pixel) and against the frame itself; a mirrored frame pixel shows the statistic
// can tell a wrong texture.
TEST(GltfExport, TheTextureShowsTheFrameAtItsAngle) {
  const test::ExportDataset& d = test::SmallExportDataset(true);
  test::TempFolder tmp;
  const int frame = 2;
  Export(ExportFormat::kObj, tmp.path(), d.poses.frames[frame].table_angle_deg, 2048);
  RgbImage tex;
  ASSERT_TRUE(ReadPng(tmp.path() + "/texture.png", tex).ok());
  const TriMesh& mesh = d.capture->scene->Mesh();
  const TriangleAtlas atlas(mesh.faces.size(), tex.width);
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(mesh, caster).ok());
  const FramePose& f = d.poses.frames[frame];
  const RgbImage& img = d.capture->images[frame];
  std::unique_ptr<SynthModel> model = SynthModel::Open(ReadModel(d.dir + "/etex/model.etex"), mesh);
  ASSERT_LT((model->meta.poses[frame].cam_from_world.matrix() - f.cam_from_world.matrix()).norm(), 1e-12);
  const SynthImage synth = RenderView(*model, f.cam_from_world, f.intrinsics, CapturedPoseCoefficients(frame),
                                      RenderOptions{2, 2, -1});
  const Mat3 world_from_cam = f.cam_from_world.linear().transpose();
  const Eigen::Vector3f eye = f.cam_from_world.inverse().translation().cast<float>();
  double vs_synth = 0, vs_frame = 0, synth_vs_frame = 0, mirrored = 0;
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      if (synth.alpha[static_cast<std::size_t>(y) * img.width + x] != 255) continue;
      const Eigen::Vector3f dir = (world_from_cam * f.intrinsics.Unproject(x + 0.5, y + 0.5)).normalized().cast<float>();
      const RayHit h = caster->Intersect(eye, dir, 0.0f, std::numeric_limits<float>::infinity());
      if (!h.hit) continue;
      const Eigen::Vector2f u0 = atlas.Uv(h.face, 0);
      const Eigen::Vector2f uv = u0 + h.b1 * (atlas.Uv(h.face, 1) - u0) + h.b2 * (atlas.Uv(h.face, 2) - u0);
      const std::uint8_t* t = tex.At(std::min(tex.width - 1, static_cast<int>(uv.x() * tex.width)),
                                     std::min(tex.height - 1, static_cast<int>(uv.y() * tex.height)));
      const std::uint8_t* s = synth.rgb.At(x, y);
      const std::uint8_t* p = img.At(x, y);
      const std::uint8_t* m = img.At(img.width - 1 - x, y);
      for (int k = 0; k < 3; ++k) {
        vs_synth += std::abs(t[k] - s[k]);
        vs_frame += std::abs(t[k] - p[k]);
        synth_vs_frame += std::abs(s[k] - p[k]);
        mirrored += std::abs(t[k] - m[k]);
      }
      ++n;
    }
  ASSERT_GT(n, 2000);
  const double scale = 1.0 / (3.0 * n);
  vs_synth *= scale, vs_frame *= scale, synth_vs_frame *= scale, mirrored *= scale;
  std::printf("baked texture over %d pixels: mean |error| %.2f against the model's synthesis, %.2f against the frame "
              "(the synthesis: %.2f, a mirrored frame pixel: %.2f)\n", n, vs_synth, vs_frame, synth_vs_frame, mirrored);
  EXPECT_LT(vs_synth, 1.5);
  EXPECT_LT(vs_frame, synth_vs_frame + 1.0);
  EXPECT_GT(mirrored, 5.0 * vs_frame);
}

}  // namespace
}  // namespace er
