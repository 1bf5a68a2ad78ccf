// `etex import middlebury` on a tiny hand-written camera file and images: the dataset it writes
// (checked by the dataset reader, poses as given, table angles from the ring), and each bad file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "common/dataset.h"
#include "common/image_io.h"
#include "common/poses.h"
#include "host/import/middlebury.h"

namespace er {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

class MiddleburyImportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = (fs::temp_directory_path() / ("er_mb_test_" + std::to_string(::getpid()))).string();
    fs::remove_all(root_);
    src_ = root_ + "/toySR";
    fs::create_directories(src_);
    // Four cameras 90 degrees apart on a ring about world +y, 0.5 m out, looking at the origin.
    for (int i = 0; i < 4; ++i) {
      const double a = -i * 90.0 * kPi / 180;  // clockwise about +y: the object turns counter-clockwise
      const Vec3 eye(0.5 * std::sin(a), 0.1, 0.5 * std::cos(a));
      cams_.push_back(LookAt(eye, Vec3::Zero(), Vec3::UnitY()));
      RgbImage img;
      img.width = 32;
      img.height = 24;
      img.data.assign(32 * 24 * 3, std::uint8_t(10 * i));
      img.At(5, 6)[0] = 255;
      images_.push_back(img);
      ASSERT_TRUE(WritePng(src_ + "/toy" + std::to_string(i) + ".png", img).ok());
    }
    WritePar(Lines());
    std::ofstream(src_ + "/toySR_good_silhouette_images.txt") << "toy0.png\ntoy2.png\ntoy3.png\n";
  }
  void TearDown() override { fs::remove_all(root_); }

  std::vector<std::string> Lines() const {
    std::vector<std::string> lines{"4"};
    for (int i = 0; i < 4; ++i) {
      char buf[1024];
      const Mat3 r = cams_[i].linear();
      const Vec3 t = cams_[i].translation();
      std::snprintf(buf, sizeof buf,
                    "toy%d.png 40 0 15.5 0 41 11.5 0 0 1 %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g",
                    i, r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2), t.x(), t.y(), t.z());
      lines.push_back(buf);
    }
    return lines;
  }
  void WritePar(const std::vector<std::string>& lines) const {
    std::ofstream out(src_ + "/toySR_par.txt");
    for (const std::string& l : lines) out << l << "\n";
  }
  // The error message of an import that must fail.
  std::string ImportError() const {
    try {
      ImportMiddlebury(src_, root_ + "/out-bad");
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  }

  std::string root_, src_;
  std::vector<Pose3> cams_;
  std::vector<RgbImage> images_;
};

TEST_F(MiddleburyImportTest, WritesASoundDatasetWithTheGivenCameras) {
  const std::string out = root_ + "/out";
  ImportMiddlebury(src_, out);
  Dataset ds;
  ASSERT_TRUE(OpenDataset(out, ds).ok());
  EXPECT_TRUE(ds.problems.empty()) << ds.problems.front();
  ASSERT_EQ(ds.Frames(Pass::kColour).size(), 4u);
  EXPECT_EQ(ds.summary.status, "complete");
  // The backdrop's level, which the alignment's silhouette term reads.
  EXPECT_DOUBLE_EQ(ds.capture["import"]["object_level"].get<double>(), 0.19);

  PosesFile poses;
  ASSERT_TRUE(ReadPoses(out + "/ground_truth/poses.json", poses).ok());
  ASSERT_EQ(poses.frames.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const FramePose& f = poses.frames[i];
    EXPECT_LT((f.cam_from_world.matrix() - cams_[i].matrix()).norm(), 1e-9);
    EXPECT_EQ(f.intrinsics.width, 32);
    EXPECT_DOUBLE_EQ(f.intrinsics.fx, 40);
    EXPECT_DOUBLE_EQ(f.intrinsics.fy, 41);
    EXPECT_DOUBLE_EQ(f.intrinsics.cx, 16.0);  // 15.5 + half a pixel: our pixel centres are at +0.5
    EXPECT_DOUBLE_EQ(f.intrinsics.cy, 12.0);
    // The cameras step clockwise about the ring, so the object turns 90 degrees counter-clockwise each frame.
    EXPECT_NEAR(f.table_angle_deg, 90.0 * i, 1e-6);
    EXPECT_NEAR(ds.Frames(Pass::kColour)[i]->measured_angle_deg, 90.0 * i, 1e-6);
    RgbImage img;
    ASSERT_TRUE(ReadPng(out + "/" + f.file, img).ok());
    EXPECT_EQ(img.data, images_[i].data);
  }
  // The good-silhouette list is kept, per frame.
  const nlohmann::json& files = ds.capture["import"]["files"];
  ASSERT_EQ(files.size(), 4u);
  EXPECT_TRUE(files[0]["good_silhouette"].get<bool>());
  EXPECT_FALSE(files[1]["good_silhouette"].get<bool>());
  EXPECT_EQ(files[1]["source"], "toy1.png");
  // A second import into the same folder is refused.
  EXPECT_THROW(ImportMiddlebury(src_, out), Error);
}

TEST_F(MiddleburyImportTest, WrongFieldCountNamesFileAndLine) {
  auto lines = Lines();
  lines[2] = lines[2].substr(0, lines[2].rfind(' '));
  WritePar(lines);
  const std::string e = ImportError();
  EXPECT_NE(e.find("toySR_par.txt line 3: expected 22 fields"), std::string::npos) << e;
  EXPECT_NE(e.find("got 21"), std::string::npos) << e;
}

TEST_F(MiddleburyImportTest, NonNumericFieldNamesFileLineAndField) {
  auto lines = Lines();
  lines[3].replace(lines[3].find(" 41 "), 4, " 4x1 ");
  WritePar(lines);
  const std::string e = ImportError();
  EXPECT_NE(e.find("toySR_par.txt line 4: field 6 is not a number: \"4x1\""), std::string::npos) << e;
}

TEST_F(MiddleburyImportTest, MissingImageIsNamed) {
  fs::remove(src_ + "/toy2.png");
  const std::string e = ImportError();
  EXPECT_NE(e.find("line 4: image"), std::string::npos) << e;
  EXPECT_NE(e.find("toy2.png is missing"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(root_ + "/out-bad/capture.json"));
}

TEST_F(MiddleburyImportTest, PrincipalPointOutsideTheImageIsRefused) {
  RgbImage small;
  small.width = 12;
  small.height = 9;
  small.data.assign(12 * 9 * 3, 0);
  ASSERT_TRUE(WritePng(src_ + "/toy1.png", small).ok());
  const std::string e = ImportError();
  EXPECT_NE(e.find("line 3: principal point"), std::string::npos) << e;
  EXPECT_NE(e.find("12x9"), std::string::npos) << e;
}

TEST_F(MiddleburyImportTest, CountLineAndRotationAreChecked) {
  auto lines = Lines();
  lines[0] = "5";
  WritePar(lines);
  std::string e = ImportError();
  EXPECT_NE(e.find("toySR_par.txt line 1: says 5 images, the file lists 4"), std::string::npos) << e;
  lines = Lines();
  lines[1].replace(lines[1].find(" 40 0 15.5 0 41 11.5 0 0 1 ") + 27, 1, "9");  // r11 -> 9...: not a rotation
  WritePar(lines);
  e = ImportError();
  EXPECT_NE(e.find("line 2: R is not a rotation"), std::string::npos) << e;
}

TEST_F(MiddleburyImportTest, UnknownGoodSilhouetteNameIsNamed) {
  std::ofstream(src_ + "/toySR_good_silhouette_images.txt") << "toy0.png\nnope.png\n";
  const std::string e = ImportError();
  EXPECT_NE(e.find("toySR_good_silhouette_images.txt line 2: nope.png is not in the camera file"), std::string::npos) << e;
}

}  // namespace
}  // namespace er
