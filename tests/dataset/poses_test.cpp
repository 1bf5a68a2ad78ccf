// The poses file: round trip and a clear error for each kind of bad file.
#include <gtest/gtest.h>

#include <fstream>

#include "common/poses.h"
#include "tests/dataset/synthetic_capture.h"

namespace er {
namespace {
using testing::TempDir;

PosesFile Sample() {
  PosesFile p;
  for (int i = 0; i < 3; ++i) {
    FramePose f;
    f.seq = 10 + i;
    f.file = "colour/0000" + std::to_string(10 + i) + ".png";
    f.light_id = i % 2;
    f.table_angle_deg = 3.0 * i + 0.125;
    f.cam_from_world = LookAt(Vec3(0.5, -0.1 * i, 0.3), Vec3::Zero(), Vec3::UnitZ()) *
                       TableFromWorld(f.table_angle_deg);
    f.intrinsics = Intrinsics{640, 480, 801.5, 799.25, 321.0, 239.5};
    p.frames.push_back(f);
  }
  p.extra = {{"mi_before", 0.25}, {"stage", "align"}};
  return p;
}

std::string WriteText(const TempDir& tmp, const std::string& text) {
  const std::string path = tmp.path() + "/poses.json";
  std::ofstream(path) << text;
  return path;
}

TEST(Poses, RoundTrip) {
  TempDir tmp;
  const PosesFile want = Sample();
  const std::string path = tmp.path() + "/poses.json";
  ASSERT_TRUE(WritePoses(path, want).ok());
  PosesFile got;
  const Status s = ReadPoses(path, got);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(got.frames.size(), want.frames.size());
  for (std::size_t i = 0; i < want.frames.size(); ++i) {
    EXPECT_EQ(got.frames[i].seq, want.frames[i].seq);
    EXPECT_EQ(got.frames[i].file, want.frames[i].file);
    EXPECT_EQ(got.frames[i].light_id, want.frames[i].light_id);
    EXPECT_DOUBLE_EQ(got.frames[i].table_angle_deg, want.frames[i].table_angle_deg);
    EXPECT_TRUE(got.frames[i].cam_from_world.isApprox(want.frames[i].cam_from_world, 1e-12));
    EXPECT_DOUBLE_EQ(got.frames[i].intrinsics.fy, want.frames[i].intrinsics.fy);
    EXPECT_DOUBLE_EQ(got.frames[i].intrinsics.cx, want.frames[i].intrinsics.cx);
  }
  EXPECT_EQ(got.extra, want.extra);
}

// Writes the sample, lets `edit` break frame 1, and returns ReadPoses' message.
std::string BreakFrame1(const TempDir& tmp, const std::function<void(nlohmann::json&)>& edit) {
  const std::string path = tmp.path() + "/poses.json";
  EXPECT_TRUE(WritePoses(path, Sample()).ok());
  nlohmann::json j;
  {
    std::ifstream in(path);
    in >> j;
  }
  edit(j["frames"][1]);
  WriteText(tmp, j.dump());
  PosesFile got;
  const Status s = ReadPoses(path, got);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Code::kInvalidArgument);
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  return s.message();
}

TEST(Poses, BadFramesNameTheFileAndTheFrame) {
  TempDir tmp;
  auto has = [](const std::string& msg, const std::string& what) {
    return msg.find(what) != std::string::npos;
  };
  std::string m = BreakFrame1(tmp, [](nlohmann::json& f) { f.erase("cam_from_world"); });
  EXPECT_TRUE(has(m, "$.frames[1].cam_from_world: missing")) << m;
  m = BreakFrame1(tmp, [](nlohmann::json& f) { f["cam_from_world"][0] = 3.0; });
  EXPECT_TRUE(has(m, "$.frames[1].cam_from_world") && has(m, "rotation")) << m;
  m = BreakFrame1(tmp, [](nlohmann::json& f) { f["seq"] = "ten"; });
  EXPECT_TRUE(has(m, "$.frames[1].seq")) << m;
  m = BreakFrame1(tmp, [](nlohmann::json& f) { f["seq"] = 10; });
  EXPECT_TRUE(has(m, "$.frames[1].seq") && has(m, "more than once")) << m;
  m = BreakFrame1(tmp, [](nlohmann::json& f) { f["intrinsics"]["fx"] = -1; });
  EXPECT_TRUE(has(m, "$.frames[1].intrinsics")) << m;
  m = BreakFrame1(tmp, [](nlohmann::json& f) { f["colour"] = 1; });
  EXPECT_TRUE(has(m, "$.frames[1].colour: unknown key")) << m;
}

TEST(Poses, BadFilesAreNamed) {
  TempDir tmp;
  PosesFile got;
  Status s = ReadPoses(tmp.path() + "/absent.json", got);
  EXPECT_EQ(s.code(), Code::kNotFound);
  std::string path = WriteText(tmp, "{\"frames\": [\n  {\"seq\": 1,\n");
  s = ReadPoses(path, got);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(path + ":"), std::string::npos) << s.message();
  path = WriteText(tmp, "{\"poses\": []}");
  s = ReadPoses(path, got);
  EXPECT_NE(s.message().find("$.frames"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace er
