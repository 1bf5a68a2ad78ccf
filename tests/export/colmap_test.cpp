// etex export --format colmap and etex import colmap: the camera models, the text model read
// back by COLMAP itself (model_converter to binary and back, model_analyzer), and the round
// trip export -> import against the simulator's poses.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "common/dataset.h"
#include "common/frame_photometry.h"
#include "common/image_io.h"
#include "common/poses.h"
#include "host/export/colmap_model.h"
#include "host/export/export_job.h"
#include "host/import/colmap_import.h"
#include "tests/export/export_fixture.h"

namespace er {
namespace {

double RotationErrorRad(const Pose3& a, const Pose3& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

double CentreErrorM(const Pose3& a, const Pose3& b) {
  return (a.inverse().translation() - b.inverse().translation()).norm();
}

std::string ExportColmap(const test::ExportDataset& d, const std::string& out) {
  ExportOptions o;
  o.dataset = d.dir;
  o.format = ExportFormat::kColmap;
  o.out = out;
  const nlohmann::json s = RunExport(o);
  EXPECT_EQ(s["images"].get<std::size_t>(), d.poses.frames.size());
  return out + "/sparse/0";
}

TEST(ColmapCameraModels, EachRowReadsBackWhatItWrites) {
  Intrinsics k{640, 480, 900.5, 900.5, 321.25, 239.75};
  k.k1 = -0.1;
  k.k2 = 0.02;
  for (const ColmapCameraModel& m : ColmapCameraModels()) {
    Intrinsics want = k;
    // The distortion each model holds; the rest zero.
    const std::string name = m.name;
    if (name == "SIMPLE_PINHOLE" || name == "PINHOLE") want.k1 = want.k2 = 0;
    if (name == "SIMPLE_RADIAL") want.k2 = 0;
    if (name == "PINHOLE" || name == "OPENCV" || name == "FULL_OPENCV") want.fy = 899.0;
    if (name == "OPENCV" || name == "FULL_OPENCV") want.p1 = 1e-3, want.p2 = -2e-3;
    if (name == "FULL_OPENCV") want.k3 = 0.005;
    std::vector<double> params;
    ASSERT_TRUE(m.from_intrinsics(want, params)) << name;
    ASSERT_EQ(static_cast<int>(params.size()), m.params) << name;
    ColmapCamera cam{1, name, want.width, want.height, params};
    const Intrinsics got = ColmapIntrinsics(cam);
    const Eigen::Vector3d p(0.3, -0.2, 1.0);  // well off the axis: the distortion shows
    EXPECT_NEAR((got.Project(p) - want.Project(p)).norm(), 0.0, 1e-12) << name;
    EXPECT_EQ(got.k3, want.k3) << name;
  }
  // A lens a model cannot hold is refused by that model, and the export picks one that can.
  Intrinsics with_k3 = k;
  with_k3.k3 = 0.01;
  std::vector<double> params;
  EXPECT_FALSE(FindColmapCameraModel("OPENCV")->from_intrinsics(with_k3, params));
  EXPECT_STREQ(ColmapModelFor(with_k3).name, "FULL_OPENCV");
  EXPECT_STREQ(ColmapModelFor(k).name, "OPENCV");
  // FULL_OPENCV's rational terms are not ours.
  ColmapCamera rational{2, "FULL_OPENCV", 640, 480, {900, 900, 320, 240, 0, 0, 0, 0, 0, 0.1, 0, 0}};
  EXPECT_THROW(ColmapIntrinsics(rational), Error);
  EXPECT_EQ(FindColmapCameraModel("OPENCV_FISHEYE"), nullptr);
}

// COLMAP converts the text model to binary and back (TXT_DIR); returns model_analyzer's log.
std::string ThroughColmap(const std::string& model, const std::string& tmp, std::string& txt_dir) {
  const std::string bin = tmp + "/bin";
  txt_dir = tmp + "/txt";
  std::filesystem::create_directories(bin);
  std::filesystem::create_directories(txt_dir);
  std::string out;
  EXPECT_EQ(test::RunCommand("colmap model_converter --input_path " + model + " --output_path " + bin +
                                 " --output_type BIN", out), 0) << out;
  EXPECT_TRUE(std::filesystem::exists(bin + "/images.bin"));
  EXPECT_EQ(test::RunCommand("colmap model_converter --input_path " + bin + " --output_path " + txt_dir +
                                 " --output_type TXT", out), 0) << out;
  EXPECT_EQ(test::RunCommand("colmap model_analyzer --path " + bin, out), 0) << out;
  return out;
}

// model_analyzer logs "Cameras: 1", "Images: 8", "Points: N".
long AnalyzerCount(const std::string& log, const std::string& what) {
  std::smatch m;
  return std::regex_search(log, m, std::regex(what + ":\\s*([0-9]+)")) ? std::stol(m[1]) : -1L;
}

TEST(ColmapExport, ColmapReadsTheModelBack) {
  ASSERT_TRUE(test::HaveTool("colmap")) << "colmap is not installed (scripts/deps installs it)";
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  const std::string model = ExportColmap(d, tmp.path() + "/colmap");
  std::string txt;
  const std::string out = ThroughColmap(model, tmp.path(), txt);
  auto count = [&](const std::string& what) { return AnalyzerCount(out, what); };
  EXPECT_EQ(count("Cameras"), 1) << out;
  EXPECT_EQ(count("Images"), static_cast<long>(d.poses.frames.size())) << out;
  EXPECT_EQ(count("Points"), static_cast<long>(d.capture->scene->Mesh().vertices.size())) << out;

  // What COLMAP wrote back is the simulator's truth: poses, lens, names.
  const ColmapModel back = ReadColmapText(txt);
  ASSERT_EQ(back.cameras.size(), 1u);
  EXPECT_EQ(back.cameras[0].model, "OPENCV");
  const Intrinsics k = ColmapIntrinsics(back.cameras[0]);
  const Intrinsics& truth_k = d.poses.frames[0].intrinsics;
  for (const Eigen::Vector3d p : {Eigen::Vector3d(0.1, 0.05, 1.0), Eigen::Vector3d(-0.3, 0.2, 1.0)})
    EXPECT_NEAR((k.Project(p) - truth_k.Project(p)).norm(), 0.0, 1e-9);
  ASSERT_EQ(back.images.size(), d.poses.frames.size());
  for (const ColmapImage& im : back.images) {
    const std::size_t i = im.id - 1;
    ASSERT_LT(i, d.poses.frames.size());
    EXPECT_EQ(im.name, std::filesystem::path(d.poses.frames[i].file).filename().string());
    EXPECT_LT(RotationErrorRad(im.cam_from_world, d.poses.frames[i].cam_from_world), 1e-9) << im.name;
    EXPECT_LT((im.cam_from_world.translation() - d.poses.frames[i].cam_from_world.translation()).norm(), 1e-9)
        << im.name;
  }
}

// A lens with k3 (which COLMAP's OPENCV lacks) goes out as FULL_OPENCV, and frames with
// different lenses as different cameras; COLMAP reads both back to the same projections.
TEST(ColmapExport, ALensWithK3IsAFullOpencvCamera) {
  ASSERT_TRUE(test::HaveTool("colmap")) << "colmap is not installed (scripts/deps installs it)";
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  PosesFile poses = d.poses;
  for (std::size_t i = 4; i < poses.frames.size(); ++i) poses.frames[i].intrinsics.k3 = 0.02;
  ASSERT_TRUE(WritePoses(tmp.path() + "/poses.json", poses).ok());
  ExportOptions o;
  o.dataset = d.dir;
  o.format = ExportFormat::kColmap;
  o.out = tmp.path() + "/colmap";
  o.poses = tmp.path() + "/poses.json";
  const nlohmann::json s = RunExport(o);
  EXPECT_EQ(s["camera_models"], nlohmann::json({"OPENCV", "FULL_OPENCV"}));
  std::string txt;
  const std::string log = ThroughColmap(o.out + "/sparse/0", tmp.path(), txt);
  EXPECT_EQ(AnalyzerCount(log, "Cameras"), 2) << log;
  const ColmapModel back = ReadColmapText(txt);
  ASSERT_EQ(back.images.size(), poses.frames.size());
  double worst = 0;
  for (const ColmapImage& im : back.images) {
    const FramePose& f = poses.frames.at(im.id - 1);
    const Intrinsics k = ColmapIntrinsics(*back.Camera(im.camera_id));
    EXPECT_EQ(k.k3, f.intrinsics.k3);
    for (const Eigen::Vector3d p : {Eigen::Vector3d(0.3, 0.2, 1.0), Eigen::Vector3d(-0.35, -0.25, 1.0)})
      worst = std::max(worst, (k.Project(p) - f.intrinsics.Project(p)).norm());
  }
  EXPECT_LT(worst, 1e-9);
}

// A capture with a calibrated photometry exports its frames as the other stages read them.
TEST(ColmapExport, FramesGoThroughTheCapturesPhotometry) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  const std::string ds = tmp.path() + "/capture";
  std::filesystem::copy(d.dir, ds, std::filesystem::copy_options::recursive);
  Photometry p;
  p.white_balance = {1.2, 1.0, 0.8};
  p.width = d.poses.frames[0].intrinsics.width;
  p.height = d.poses.frames[0].intrinsics.height;
  p.vignetting = {-0.2, 0.0, 0.0};
  p.vignetting_centre_px = {0.5 * p.width, 0.5 * p.height};
  std::ofstream(ds + "/calibration.json") << nlohmann::json{{"photometry", PhotometryToJson(p)}}.dump(1);
  ExportOptions o;
  o.dataset = ds;
  o.format = ExportFormat::kColmap;
  o.out = tmp.path() + "/colmap";
  o.poses = ds + "/ground_truth/poses.json";
  RunExport(o);
  const FramePose& f = d.poses.frames[0];
  RgbImage raw, exported;
  ASSERT_TRUE(ReadPng(ds + "/" + f.file, raw).ok());
  ASSERT_TRUE(ReadPng(o.out + "/images/" + std::filesystem::path(f.file).filename().string(), exported).ok());
  RgbImage want = raw;
  ASSERT_TRUE(CorrectFrame(p, want).ok());
  EXPECT_EQ(exported.data, want.data);
  EXPECT_NE(exported.data, raw.data);
}

TEST(ColmapExport, ImportKeepsEveryPose) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  ExportColmap(d, tmp.path() + "/colmap");
  ImportColmap({tmp.path() + "/colmap", "", tmp.path() + "/imported"});

  Dataset ds;
  ASSERT_TRUE(OpenDataset(tmp.path() + "/imported", ds).ok());
  EXPECT_TRUE(ds.problems.empty()) << ds.problems.front();
  PosesFile back;
  ASSERT_TRUE(ReadPoses(tmp.path() + "/imported/ground_truth/poses.json", back).ok());
  ASSERT_EQ(back.frames.size(), d.poses.frames.size());
  double worst_rad = 0, worst_m = 0, worst_angle = 0;
  for (std::size_t i = 0; i < back.frames.size(); ++i) {
    const FramePose& a = d.poses.frames[i];
    const FramePose& b = back.frames[i];
    worst_rad = std::max(worst_rad, RotationErrorRad(a.cam_from_world, b.cam_from_world));
    worst_m = std::max(worst_m, CentreErrorM(a.cam_from_world, b.cam_from_world));
    worst_m = std::max(worst_m, (a.cam_from_world.translation() - b.cam_from_world.translation()).norm());
    EXPECT_EQ(b.intrinsics.fx, a.intrinsics.fx);
    EXPECT_EQ(b.intrinsics.cx, a.intrinsics.cx);
    EXPECT_EQ(b.intrinsics.cy, a.intrinsics.cy);
    EXPECT_EQ(b.intrinsics.k1, a.intrinsics.k1);
    EXPECT_EQ(b.intrinsics.p2, a.intrinsics.p2);
    // The table angles come back from the cameras' ring (the capture turned 45 degrees a frame).
    const double da = std::abs(std::remainder(b.table_angle_deg - a.table_angle_deg, 360.0));
    worst_angle = std::max(worst_angle, da);
    RgbImage want, got;
    ASSERT_TRUE(ReadPng(d.dir + "/" + a.file, want).ok());
    ASSERT_TRUE(ReadPng(tmp.path() + "/imported/" + b.file, got).ok());
    EXPECT_EQ(got.data, want.data) << b.file;
  }
  EXPECT_LT(worst_rad, 1e-6);
  EXPECT_LT(worst_m, 1e-6);
  EXPECT_LT(worst_angle, 1e-6);
  std::printf("colmap round trip: worst rotation %.3g rad, worst position %.3g m, worst table angle %.3g deg\n",
              worst_rad, worst_m, worst_angle);
}

// A model as COLMAP's own reconstruction leaves it: SIMPLE_RADIAL (its default), RADIAL and
// PINHOLE cameras, 2D points on the images' second lines, a model folder under sparse/0 with the
// images beside it in images/ under subfolders.
TEST(ColmapImport, ReadsTheRadialModelsAndTheProjectLayout) {
  const test::ExportDataset& d = test::SmallExportDataset(false);
  test::TempFolder tmp;
  const std::string project = tmp.path() + "/project";
  std::filesystem::create_directories(project + "/sparse/0");
  std::filesystem::create_directories(project + "/images/cam");
  const char* models[] = {"SIMPLE_RADIAL", "RADIAL", "PINHOLE"};
  std::ofstream cams(project + "/sparse/0/cameras.txt"), imgs(project + "/sparse/0/images.txt");
  cams << "# Camera list\n";
  for (int c = 0; c < 3; ++c) {
    cams << c + 1 << " " << models[c] << " 160 120 ";
    if (c == 0) cams << "226 80.5 59.5 -0.05\n";
    if (c == 1) cams << "226 80.5 59.5 -0.05 0.01\n";
    if (c == 2) cams << "226 225 80.5 59.5\n";
  }
  imgs << "# Image list\n";
  for (int i = 0; i < 3; ++i) {
    const FramePose& f = d.poses.frames[i];
    const Eigen::Quaterniond q(f.cam_from_world.linear());
    const Vec3 t = f.cam_from_world.translation();
    char line[512];
    std::snprintf(line, sizeof line, "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %d cam/v%d.png\n", 10 + i, q.w(), q.x(),
                  q.y(), q.z(), t.x(), t.y(), t.z(), i + 1, i);
    imgs << line << "12.5 40.25 -1 60.0 70.0 3\n";
    std::filesystem::copy_file(d.dir + "/" + f.file, project + "/images/cam/v" + std::to_string(i) + ".png");
  }
  cams.close();
  imgs.close();
  ImportColmap({project, "", tmp.path() + "/imported"});
  PosesFile back;
  ASSERT_TRUE(ReadPoses(tmp.path() + "/imported/ground_truth/poses.json", back).ok());
  ASSERT_EQ(back.frames.size(), 3u);
  const Intrinsics& a = back.frames[0].intrinsics;
  EXPECT_EQ(a.fx, 226);
  EXPECT_EQ(a.fy, 226);
  EXPECT_EQ(a.cx, 80.5);
  EXPECT_EQ(a.k1, -0.05);
  EXPECT_EQ(a.k2, 0);
  EXPECT_EQ(back.frames[1].intrinsics.k2, 0.01);
  EXPECT_EQ(back.frames[2].intrinsics.fy, 225);
  EXPECT_FALSE(back.frames[2].intrinsics.HasDistortion());
  for (int i = 0; i < 3; ++i)
    EXPECT_LT(RotationErrorRad(back.frames[i].cam_from_world, d.poses.frames[i].cam_from_world), 1e-9);

  // Refusals: a fisheye camera, an image that is not there, a folder already holding a capture.
  EXPECT_THROW(ImportColmap({project, "", tmp.path() + "/imported"}), Error);
  std::ofstream(project + "/sparse/0/cameras.txt", std::ios::app) << "4 OPENCV_FISHEYE 160 120 1 1 1 1 0 0 0 0\n";
  EXPECT_THROW(ImportColmap({project, "", tmp.path() + "/again"}), Error);
  EXPECT_THROW(ImportColmap({tmp.path() + "/nothing", "", tmp.path() + "/again2"}), Error);
}

}  // namespace
}  // namespace er
