// OpenDataset names what is wrong with a damaged capture folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/dataset.h"
#include "common/dataset_writer.h"
#include "common/image_io.h"
#include "tests/dataset/synthetic_capture.h"

namespace er {
namespace {
namespace fs = std::filesystem;
using testing::MakeCapture;
using testing::SyntheticCapture;
using testing::TempDir;

// Stores the capture, skipping the messages at `skip` indices.
std::string Write(const TempDir& tmp, const SyntheticCapture& c, std::vector<std::size_t> skip = {}) {
  DatasetWriter w(tmp.path());
  for (std::size_t i = 0; i < c.messages.size(); ++i) {
    if (std::find(skip.begin(), skip.end(), i) != skip.end()) continue;
    EXPECT_TRUE(w.Store(c.messages[i]).ok());
  }
  return w.SessionDir(c.spec.session_id);
}

// The problems that mention every one of `words`.
int Mentions(const Dataset& d, std::initializer_list<std::string> words) {
  int n = 0;
  for (const std::string& p : d.problems) {
    bool all = true;
    for (const std::string& w : words) all = all && p.find(w) != std::string::npos;
    n += all;
  }
  return n;
}

std::string All(const Dataset& d) {
  std::string s;
  for (const auto& p : d.problems) s += "\n  " + p;
  return s;
}

TEST(OpenDataset, NotACaptureFails) {
  TempDir tmp;
  Dataset d;
  EXPECT_EQ(OpenDataset(tmp.path(), d).code(), Code::kNotFound);
  EXPECT_EQ(OpenDataset(tmp.path() + "/nope", d).code(), Code::kNotFound);
}

TEST(OpenDataset, DeletedPngIsNamed) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  const std::string dir = Write(tmp, c);
  const FrameTag& t = c.frame_tags[3];
  fs::remove(dir + "/" + FrameFileName(t));
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  EXPECT_EQ(d.problems.size(), 1u) << All(d);
  EXPECT_EQ(Mentions(d, {FrameFileName(t), "missing"}), 1) << All(d);
}

TEST(OpenDataset, ChangedPixelIsACrcMismatch) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  const std::string dir = Write(tmp, c);
  const FrameTag& t = c.frame_tags[c.spec.range];  // the first colour frame
  const std::string path = dir + "/" + FrameFileName(t);
  RgbImage img;
  ASSERT_TRUE(ReadPng(path, img).ok());
  img.At(2, 3)[1] ^= 0x10;
  ASSERT_TRUE(WritePng(path, img).ok());  // a valid PNG, one pixel off
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  EXPECT_EQ(d.problems.size(), 1u) << All(d);
  EXPECT_EQ(Mentions(d, {FrameFileName(t), "CRC32C"}), 1) << All(d);
  // Without checking, the file is not read.
  Dataset quick;
  ASSERT_TRUE(OpenDataset(dir, quick, false).ok());
  EXPECT_TRUE(quick.problems.empty()) << All(quick);
}

TEST(OpenDataset, ChangedRangeBytesAndExtraFilesAreNamed) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  const std::string dir = Write(tmp, c);
  const FrameTag& t = c.frame_tags[0];
  { std::ofstream(dir + "/" + FrameFileName(t), std::ios::app) << "x"; }
  { std::ofstream(dir + "/colour/000999.png") << "stray"; }
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  EXPECT_EQ(Mentions(d, {FrameFileName(t), "CRC32C"}), 1) << All(d);
  EXPECT_EQ(Mentions(d, {"colour/000999.png", "extra"}), 1) << All(d);
  EXPECT_EQ(d.problems.size(), 2u) << All(d);
}

TEST(OpenDataset, TornLastTagLineIsNamed) {
  TempDir tmp;
  SyntheticCapture c = MakeCapture();
  // The receiver died while appending the last frame's line: the frame file exists, the line
  // is cut short, the session never ended.
  const std::string dir = Write(tmp, c, {c.end_index});
  const std::string tags = dir + "/tags.jsonl";
  std::string text;
  {
    std::ifstream in(tags);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  text.resize(text.size() - 30);
  { std::ofstream(tags, std::ios::trunc) << text; }
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  const std::string line = std::to_string(c.frame_tags.size());
  EXPECT_EQ(Mentions(d, {"tags.jsonl line " + line, "torn"}), 1) << All(d);
  // Its frame file is now not referenced by any tag.
  EXPECT_EQ(Mentions(d, {FrameFileName(c.frame_tags.back()), "extra"}), 1) << All(d);
  EXPECT_EQ(d.tags.size(), c.frame_tags.size() - 1);
}

TEST(OpenDataset, MissingSeqIsNamed) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  const std::size_t lost = 5;  // a colour frame, seq 5
  const std::string dir = Write(tmp, c, {lost});
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  ASSERT_EQ(d.missing_seqs, std::vector<std::uint64_t>{5}) << All(d);
  EXPECT_EQ(Mentions(d, {"missing seq 5"}), 1) << All(d);
  EXPECT_EQ(Mentions(d, {"colour", "3 frames stored", "says 4"}), 1) << All(d);
}

TEST(OpenDataset, CountThatDiffersFromSessionEndIsNamed) {
  TempDir tmp;
  SyntheticCapture c = MakeCapture();
  c.messages[c.end_index].tag["frames"]["range"] = c.spec.range + 1;
  const std::string dir = Write(tmp, c);
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  EXPECT_EQ(d.problems.size(), 1u) << All(d);
  EXPECT_EQ(Mentions(d, {"range", "2 frames stored", "says 3"}), 1) << All(d);
}

TEST(OpenDataset, ReceivingCaptureWithoutEndHasNoFalseProblems) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  const std::string dir = Write(tmp, c, {c.end_index});
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  EXPECT_EQ(d.summary.status, "receiving");
  EXPECT_TRUE(d.problems.empty()) << All(d);
}

TEST(FrameFileName, FollowsTheLayout) {
  FrameTag t;
  t.seq = 42;
  t.pass = Pass::kColour;
  EXPECT_EQ(FrameFileName(t), "colour/000042.png");
  t.pass = Pass::kRange;
  EXPECT_EQ(FrameFileName(t), "range/000042.ply");
  t.pass = Pass::kCalibration;
  t.seq = 1234567;
  EXPECT_EQ(FrameFileName(t), "calibration/1234567.png");
}

TEST(IsSafeAttachmentName, OnlyRelativeNamesUnderTheTwoFolders) {
  EXPECT_TRUE(IsSafeAttachmentName("ground_truth/mesh.ply"));
  EXPECT_TRUE(IsSafeAttachmentName("attachments/logs/rigd.log"));
  for (const char* bad : {"", "mesh.ply", "/etc/passwd", "ground_truth/../x", "ground_truth/",
                          "ground_truth//x", "ground_truth/./x", "attachments/a/../../x",
                          "other/x", "ground_truth\\x", "../ground_truth/x"})
    EXPECT_FALSE(IsSafeAttachmentName(bad)) << bad;
}

}  // namespace
}  // namespace er
