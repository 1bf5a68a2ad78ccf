// rigd --preflight: the spool estimate against real message sizes, the spool and camera checks,
// the whole preflight on the simulated rig, and the CLI's output and exit codes.
#include "firmware/preflight.h"

#include <spawn.h>
#include <sys/wait.h>
#include <fcntl.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "common/atomic_file.h"
#include "common/frame_tag.h"
#include "common/range_scan.h"
#include "common/wire.h"
#include "test_util.h"
#include "tests/support/small_sim_json.h"

extern char** environ;

namespace er {
namespace {

namespace fs = std::filesystem;

RigConfig Sim() {
  RigConfig c;
  Status s = LoadRigConfig(ER_SOURCE_DIR "/rig-config/sim.json", c);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return c;
}

// Bytes a real spooled colour frame and a real full-grid range frame take.
std::uint64_t RealColourBytes(const RigConfig& c) {
  FrameTag t;
  t.session_id = "20261213T151043Z-971f";
  t.pixel_format = "RGB24";
  t.device = "v4l2:/dev/video0";
  t.width = c.camera.width;
  t.height = c.camera.height;
  const std::vector<std::uint8_t> px(static_cast<std::size_t>(c.camera.width) * c.camera.height * 3);
  return EncodePrefix(MessageType::kFrame, t.ToJson().dump(), px).size() + px.size();
}

// A line-laser profile: an entry per image row and peak (sim.json's range pass).
std::uint64_t RealRangeBytes(const RigConfig& c) {
  RangeScan scan;
  scan.Resize(c.camera.height, c.range_scanner.peaks_per_line);
  std::fill(scan.valid.begin(), scan.valid.end(), 1);
  const std::vector<std::uint8_t> ply = RangeScanPlyBytes(scan);
  FrameTag t;
  t.pixel_format = "PLY";
  return EncodePrefix(MessageType::kFrame, t.ToJson().dump(), ply).size() + ply.size();
}

TEST(Preflight, ScanSizeBoundsTheRealMessagesTightly) {
  const RigConfig c = Sim();
  ASSERT_EQ(c.range_scanner.backend, "line-laser");
  const ScanSize size = EstimateScanSize(c, c.profiles.at("default"));
  // 400 stops, a profile per laser at each.
  EXPECT_EQ(size.frames, 800u + 120u);
  const double real = 800.0 * RealRangeBytes(c) + 120.0 * RealColourBytes(c);
  EXPECT_GE(static_cast<double>(size.bytes), real);
  EXPECT_LE(static_cast<double>(size.bytes), real * 1.05);
  // Two lights: the colour pass runs twice.
  const ScanSize two = EstimateScanSize(c, c.profiles.at("two-lights"));
  EXPECT_EQ(two.frames, 800u + 240u);
  EXPECT_NEAR(static_cast<double>(two.bytes - size.bytes), 120.0 * RealColourBytes(c),
              120.0 * 8192);
  // The calibration sweep: the white card twice at each of 12 exposures, then per tilt and stop
  // a frame under each light and one per laser.
  const ScanSize cal = EstimateScanSize(c, c.profiles.at("calibrate"));
  EXPECT_EQ(cal.frames, 12u * 2u + 37u * 2u * (2u + 2u));
  EXPECT_NEAR(static_cast<double>(cal.bytes), 320.0 * RealColourBytes(c), 320.0 * 8192);
  // A range finder: one grid a stop.
  RigConfig dense = test::SimRigConfig();
  const ScanSize grid = EstimateScanSize(dense, dense.profiles.at("default"));
  EXPECT_EQ(grid.frames, 12u + 120u);
}

TEST(Preflight, SpoolRoomPassesOrNamesTheSpoolDir) {
  const RigConfig c = Sim();
  PreflightOptions o;
  const ScanSize size = EstimateScanSize(c, c.profiles.at("default"));
  const auto need = static_cast<std::uint64_t>(size.bytes * o.spool_margin) + o.spool_reserve_bytes;
  EXPECT_TRUE(CheckSpoolRoom(c, o, need + 1, "/x").ok);
  const PreflightCheck small = CheckSpoolRoom(c, o, need - 1024, "/x");
  EXPECT_FALSE(small.ok);
  EXPECT_EQ(small.detail.rfind("$.uplink.spool_dir:", 0), 0u) << small.detail;
  o.profile = "nope";
  const PreflightCheck none = CheckSpoolRoom(c, o, 1ull << 40, "/x");
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.detail.find("$.profiles"), std::string::npos);
}

TEST(Preflight, FreeBytesOfAFolderNotYetMadeAreItsParents) {
  test::TempDir tmp;
  std::uint64_t free_bytes = 0;
  std::string at;
  ASSERT_TRUE(FreeBytesAt(tmp.path() + "/spool/not/yet", free_bytes, at).ok());
  EXPECT_EQ(at, tmp.path());
  EXPECT_GT(free_bytes, 0u);
}

bool AllOk(const std::vector<PreflightCheck>& checks, std::string& why) {
  bool ok = true;
  for (const PreflightCheck& c : checks)
    if (!c.ok) {
      ok = false;
      why += c.name + ": " + c.detail + "\n";
    }
  return ok;
}

TEST(Preflight, TheSimulatedRigPassesEveryCheck) {
  test::TempDir tmp;
  RigConfig c = Sim();
  c.uplink.spool_dir = tmp.path() + "/spool";
  VirtualClock clock;
  const std::vector<PreflightCheck> checks = RunPreflight(c, PreflightOptions{}, clock);
  std::string why;
  EXPECT_TRUE(AllOk(checks, why)) << why;
  // Every line, the table, the camera (format and a frame), the scanner, lights, button, LED,
  // the button's LED and the spool.
  EXPECT_EQ(checks.size(), c.lines.size() + 1 + 1 + 1 + c.lights.size() + 1 + 1 + 1 + 2 + 1);
  std::ostringstream out;
  EXPECT_EQ(PrintPreflight(checks, out), 0);
  EXPECT_NE(out.str().find("all "), std::string::npos);
}

TEST(Preflight, AFormatTheCameraRefusesNamesPixelFormat) {
  test::TempDir tmp;
  RigConfig c = Sim();
  c.uplink.spool_dir = tmp.path();
  c.camera.pixel_format = "YUYV";  // the simulated camera gives RGB24 only
  VirtualClock clock;
  const std::vector<PreflightCheck> checks = RunPreflight(c, PreflightOptions{}, clock);
  const PreflightCheck* format = nullptr;
  for (const PreflightCheck& k : checks)
    if (k.name == "camera format") format = &k;
  ASSERT_NE(format, nullptr);
  EXPECT_FALSE(format->ok);
  EXPECT_EQ(format->detail.rfind("$.camera.pixel_format:", 0), 0u) << format->detail;
  EXPECT_NE(format->detail.find("RGB24"), std::string::npos) << format->detail;
  std::ostringstream out;
  EXPECT_EQ(PrintPreflight(checks, out), 1);
}

TEST(Preflight, AMissingDeviceFailsItsCheckAndTheOthersStillRun) {
  test::TempDir tmp;
  RigConfig c = Sim();
  c.uplink.spool_dir = tmp.path();
  c.camera.backend = "v4l2";
  c.camera.device = tmp.path() + "/video7";
  VirtualClock clock;
  const std::vector<PreflightCheck> checks = RunPreflight(c, PreflightOptions{}, clock);
  int failed = 0;
  for (const PreflightCheck& k : checks) {
    if (k.ok || k.name == "range scanner") continue;  // the line lasers' camera is the one missing
    ++failed;
    EXPECT_EQ(k.name, "camera");
    EXPECT_NE(k.detail.find("$.camera"), std::string::npos);
    EXPECT_NE(k.detail.find("video7"), std::string::npos);
  }
  EXPECT_EQ(failed, 1);
  EXPECT_GT(checks.size(), c.lines.size() + 4);
}

// The CLI, as an operator runs it.
const std::string kRigd = std::string(ER_BIN_DIR) + "/rigd";

int RunRigd(const std::vector<std::string>& args, const std::string& log, std::string& output) {
  std::vector<std::string> all = test::ProgramCommand(kRigd);
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const bool spawned = posix_spawn(&pid, all[0].c_str(), &fa, nullptr, argv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&fa);
  if (!spawned) return -1;
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  output = ss.str();
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(PreflightCli, SimRigIsOkAndAnImpossibleFormatFailsNamingTheField) {
  if (!fs::exists(kRigd)) GTEST_SKIP() << kRigd << " is not built";
  test::TempDir tmp;
  std::string out;
  EXPECT_EQ(RunRigd({"--preflight", "--config", ER_SOURCE_DIR "/rig-config/sim.json", "--spool",
                     tmp.path() + "/spool"},
                    tmp.path() + "/a.log", out),
            0)
      << out;
  EXPECT_NE(out.find("ok    camera frame"), std::string::npos) << out;

  std::ifstream in(ER_SOURCE_DIR "/rig-config/sim.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["camera"]["pixel_format"] = "MJPG";
  const std::string cfg = tmp.path() + "/mjpg.json";
  ASSERT_TRUE(WriteFileAtomic(cfg, j.dump(2)).ok());
  EXPECT_EQ(RunRigd({"--preflight", "--config", cfg, "--spool", tmp.path()}, tmp.path() + "/b.log", out), 1)
      << out;
  EXPECT_NE(out.find("FAIL  camera format: $.camera.pixel_format"), std::string::npos) << out;
}

}  // namespace
}  // namespace er
