// DatasetWriter + OpenDataset: round trip, duplicates, resuming a folder, derived ground truth.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/dataset.h"
#include "common/dataset_writer.h"
#include "common/image_io.h"
#include "common/poses.h"
#include "common/json_reader.h"
#include "tests/dataset/synthetic_capture.h"

namespace er {
namespace {
namespace fs = std::filesystem;
using testing::MakeCapture;
using testing::SyntheticCapture;
using testing::TempDir;

int CountLines(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

void StoreAll(DatasetWriter& w, const SyntheticCapture& c) {
  for (const Message& m : c.messages) ASSERT_TRUE(w.Store(m).ok()) << m.tag.dump();
}

TEST(DatasetWriter, RoundTripThroughOpenDataset) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  {
    DatasetWriter w(tmp.path());
    StoreAll(w, c);
  }
  Dataset d;
  ASSERT_TRUE(OpenDataset(tmp.path() + "/" + c.spec.session_id, d).ok());
  EXPECT_TRUE(d.problems.empty()) << d.problems.front();
  EXPECT_EQ(d.summary.session_id, c.spec.session_id);
  EXPECT_EQ(d.summary.status, "complete");
  EXPECT_EQ(d.summary.profile, "default");
  EXPECT_EQ(d.summary.received["range"], c.spec.range);
  EXPECT_EQ(d.summary.received["colour"], c.spec.colour);
  EXPECT_EQ(d.summary.expected["colour"], c.spec.colour);
  EXPECT_EQ(d.rig_config.value("name", ""), "test-rig");
  EXPECT_TRUE(d.calibration.contains("camera"));
  EXPECT_TRUE(d.missing_seqs.empty());
  ASSERT_EQ(d.tags.size(), c.frame_tags.size());
  for (std::size_t i = 0; i < d.tags.size(); ++i) {
    const FrameTag& want = c.frame_tags[i];
    const FrameTag& got = d.tags[i];
    EXPECT_EQ(got.seq, want.seq);
    EXPECT_EQ(got.pass, want.pass);
    EXPECT_DOUBLE_EQ(got.measured_angle_deg, want.measured_angle_deg);
    EXPECT_EQ(got.capture_ns, want.capture_ns);
    EXPECT_EQ(got.payload_crc32c, want.payload_crc32c);
  }
  // The stored files hold exactly the payloads: PNG pixels for colour, bytes for range.
  for (std::size_t i = 0; i < c.messages.size(); ++i) {
    const Message& m = c.messages[i];
    if (m.type != MessageType::kFrame) continue;
    FrameTag t;
    ASSERT_TRUE(FrameTag::FromJson(m.tag, t).ok());
    if (t.pass == Pass::kColour) {
      RgbImage img;
      ASSERT_TRUE(ReadPng(d.PathOf(t), img).ok());
      EXPECT_EQ(img.width, t.width);
      EXPECT_EQ(img.data, m.payload);
    } else {
      std::string bytes;
      ASSERT_TRUE(ReadFile(d.PathOf(t), bytes).ok());
      EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), m.payload);
    }
  }
  const auto colour = d.Frames(Pass::kColour, 0);
  ASSERT_EQ(colour.size(), static_cast<std::size_t>(c.spec.colour));
  for (std::size_t i = 0; i < colour.size(); ++i) EXPECT_EQ(colour[i]->step_index, int(i));
}

TEST(DatasetWriter, DerivesGroundTruthFilesAtSessionEnd) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  DatasetWriter w(tmp.path());
  StoreAll(w, c);
  const std::string gt = w.SessionDir(c.spec.session_id) + "/ground_truth";
  PosesFile poses;
  ASSERT_TRUE(ReadPoses(gt + "/poses.json", poses).ok());
  ASSERT_EQ(poses.frames.size(), static_cast<std::size_t>(c.spec.colour));
  for (const FramePose& f : poses.frames) {
    const std::size_t i = f.seq - 1;  // frame i has seq i + 1 (seq 0 is the session start)
    ASSERT_LT(i, c.frame_tags.size());
    EXPECT_EQ(c.frame_tags[i].pass, Pass::kColour);
    EXPECT_EQ(f.file, FrameFileName(c.frame_tags[i]));
    EXPECT_NEAR(f.table_angle_deg, c.true_angles[i], 1e-12);
    EXPECT_TRUE(f.cam_from_world.isApprox(c.true_poses[i], 1e-9));
    EXPECT_EQ(f.intrinsics.width, c.spec.width);
  }
  nlohmann::json angles, scans;
  ASSERT_TRUE(ReadJsonFile(gt + "/table_angles.json", angles).ok());
  ASSERT_EQ(angles["frames"].size(), c.frame_tags.size());
  for (const auto& a : angles["frames"]) {
    const std::size_t i = a["seq"].get<std::uint64_t>() - 1;
    EXPECT_NEAR(a["true_deg"].get<double>(), c.true_angles[i], 1e-12);
    EXPECT_NEAR(a["measured_deg"].get<double>(), c.frame_tags[i].measured_angle_deg, 1e-12);
  }
  ASSERT_TRUE(ReadJsonFile(gt + "/range_poses.json", scans).ok());
  ASSERT_EQ(scans["scans"].size(), static_cast<std::size_t>(c.spec.range));
  Pose3 p;
  ASSERT_TRUE(PoseFromJson(scans["scans"][1]["scanner_from_world"], p, "scan").ok());
  const std::size_t i = scans["scans"][1]["seq"].get<std::uint64_t>() - 1;
  EXPECT_TRUE(p.isApprox(c.true_poses[i], 1e-9));
}

TEST(DatasetWriter, DuplicateIsReackedAndNotStoredTwice) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  DatasetWriter w(tmp.path());
  StoreOutcome o;
  ASSERT_TRUE(w.Store(c.messages[0], &o).ok());
  ASSERT_TRUE(w.Store(c.messages[3], &o).ok());
  EXPECT_FALSE(o.duplicate);
  ASSERT_TRUE(w.Store(c.messages[3], &o).ok());
  EXPECT_TRUE(o.duplicate);
  ASSERT_TRUE(w.Store(c.messages[0], &o).ok());
  EXPECT_TRUE(o.duplicate);
  EXPECT_EQ(CountLines(w.SessionDir(c.spec.session_id) + "/tags.jsonl"), 1);
}

TEST(DatasetWriter, DuplicateSeqWithDifferentContentIsAnError) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  DatasetWriter w(tmp.path());
  ASSERT_TRUE(w.Store(c.messages[0]).ok());
  const Message& original = c.messages[4];  // a colour frame
  ASSERT_TRUE(w.Store(original).ok());
  FrameTag t;
  ASSERT_TRUE(FrameTag::FromJson(original.tag, t).ok());
  std::vector<std::uint8_t> other = original.payload;
  other[0] ^= 0xFF;
  t.payload_crc32c = testing::Crc(other);
  const Status s = w.Store(testing::ThroughWire(testing::FrameMessage(t, other)));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Code::kDataLoss);
  EXPECT_NE(s.message().find("seq " + std::to_string(t.seq)), std::string::npos) << s.message();
  // The stored frame is untouched.
  RgbImage img;
  ASSERT_TRUE(ReadPng(w.SessionDir(t.session_id) + "/" + FrameFileName(t), img).ok());
  EXPECT_EQ(img.data, original.payload);
  EXPECT_EQ(CountLines(w.SessionDir(t.session_id) + "/tags.jsonl"), 1);
}

TEST(DatasetWriter, RejectsBadFramesAndNames) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  DatasetWriter w(tmp.path());
  FrameTag t;
  ASSERT_TRUE(FrameTag::FromJson(c.messages[4].tag, t).ok());
  Message bad_crc = c.messages[4];
  bad_crc.payload[1] ^= 1;  // the tag's payload_crc32c no longer matches
  EXPECT_EQ(w.Store(bad_crc).code(), Code::kDataLoss);
  FrameTag short_tag = t;
  std::vector<std::uint8_t> short_payload(c.messages[4].payload.begin(),
                                          c.messages[4].payload.end() - 3);
  short_tag.payload_crc32c = testing::Crc(short_payload);
  EXPECT_EQ(w.Store(testing::FrameMessage(short_tag, short_payload)).code(),
            Code::kInvalidArgument);
  Message evil = c.messages[c.end_index - 1];  // an attachment
  evil.tag["name"] = "ground_truth/../../escape.txt";
  EXPECT_EQ(w.Store(evil).code(), Code::kInvalidArgument);
  Message bad_id = c.messages[0];
  bad_id.tag["session_id"] = "../up";
  EXPECT_EQ(w.Store(bad_id).code(), Code::kInvalidArgument);
  EXPECT_FALSE(fs::exists(tmp.path() + "/escape.txt"));
  EXPECT_FALSE(fs::exists(fs::path(tmp.path()).parent_path() / "escape.txt"));
}

TEST(DatasetWriter, ReopenedFolderDedupesWhatIsStored) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  const std::size_t half = c.messages.size() / 2;
  {
    DatasetWriter w(tmp.path());
    for (std::size_t i = 0; i < half; ++i) ASSERT_TRUE(w.Store(c.messages[i]).ok());
  }
  DatasetWriter w(tmp.path());  // a restarted receiver: the rig resends everything unacked
  int duplicates = 0;
  for (const Message& m : c.messages) {
    StoreOutcome o;
    ASSERT_TRUE(w.Store(m, &o).ok());
    duplicates += o.duplicate;
  }
  EXPECT_EQ(duplicates, static_cast<int>(half));
  Dataset d;
  ASSERT_TRUE(OpenDataset(w.SessionDir(c.spec.session_id), d).ok());
  EXPECT_TRUE(d.problems.empty()) << d.problems.front();
  EXPECT_EQ(d.tags.size(), c.frame_tags.size());
}

TEST(DatasetWriter, ResumeCutsATornLastLineAndKeepsAnOrphanFrameFile) {
  TempDir tmp;
  const SyntheticCapture c = MakeCapture();
  const std::string dir = tmp.path() + "/" + c.spec.session_id;
  {
    DatasetWriter w(tmp.path());
    for (std::size_t i = 0; i < 4; ++i) ASSERT_TRUE(w.Store(c.messages[i]).ok());
  }
  // A receiver killed mid-append (seq 4's line torn), and one killed between a frame file and
  // its tag line (seq 5's file exists, no line).
  {
    std::ofstream out(dir + "/tags.jsonl", std::ios::app);
    out << c.frame_tags[3].ToJson().dump().substr(0, 40);
  }
  {
    DatasetWriter w2(tmp.path() + "/scratch");
    ASSERT_TRUE(w2.Store(c.messages[0]).ok());
    ASSERT_TRUE(w2.Store(c.messages[5]).ok());
    fs::create_directories(dir + "/colour");
    fs::copy_file(tmp.path() + "/scratch/" + c.spec.session_id + "/" +
                      FrameFileName(c.frame_tags[4]),
                  dir + "/" + FrameFileName(c.frame_tags[4]));
  }
  DatasetWriter w(tmp.path());
  for (const Message& m : c.messages) ASSERT_TRUE(w.Store(m).ok()) << m.tag.dump();
  Dataset d;
  ASSERT_TRUE(OpenDataset(dir, d).ok());
  EXPECT_TRUE(d.problems.empty()) << d.problems.front();
  EXPECT_EQ(CountLines(dir + "/tags.jsonl"), static_cast<int>(c.frame_tags.size()));
}

}  // namespace
}  // namespace er
