// rigd as a program: its CLI, its exit codes, a whole scan streamed to an in-test host, a
// restart that resends what an absent host missed, and SIGTERM mid-scan.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "common/atomic_file.h"
#include "test_host.h"
#include "test_rig.h"

extern char** environ;

namespace er {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::TestHost;

const std::string kRigd = std::string(ER_BIN_DIR) + "/rigd";

// Starts rigd with its stdout and stderr in `log`; returns the pid (or -1).
pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  std::vector<std::string> all = test::ProgramCommand(kRigd);
  all.insert(all.end(), args.begin(), args.end());
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  if (posix_spawn(&pid, all[0].c_str(), &fa, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct Result {
  int code = -1;
  std::string output;
};

Result RunRigd(const std::vector<std::string>& args, const std::string& dir) {
  const std::string log = dir + "/rigd.log";
  Result r;
  pid_t pid = Spawn(args, log);
  if (pid < 0) return r;
  r.code = Wait(pid);
  (void)ReadFile(log, r.output);
  return r;
}

class Rigd : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kRigd)) GTEST_SKIP() << kRigd << " is not built";
  }
  // The small sim rig's config as a file; returns its path.
  std::string WriteConfig(const nlohmann::json& j, const std::string& name = "rig.json") {
    const std::string path = tmp_.path() + "/" + name;
    EXPECT_TRUE(WriteFileAtomic(path, j.dump(2)).ok());
    return path;
  }
  std::string SpoolDir() const { return tmp_.path() + "/spool"; }
  TempDir tmp_;
};

TEST_F(Rigd, HelpTellsTheOptionsAndBadArgumentsExit2) {
  Result r = RunRigd({"--help"}, tmp_.path());
  EXPECT_EQ(r.code, 0);
  for (const char* opt : {"--config", "--scan", "--check-config", "--host", "--port", "--spool",
                          "--clock", "--drain-timeout", "--log-level", "Exit codes"})
    EXPECT_NE(r.output.find(opt), std::string::npos) << opt;
  EXPECT_EQ(RunRigd({"--no-such-option"}, tmp_.path()).code, 2);
  EXPECT_EQ(RunRigd({"--port", "70000"}, tmp_.path()).code, 2);
  EXPECT_EQ(RunRigd({"--clock", "sundial"}, tmp_.path()).code, 2);
  EXPECT_EQ(RunRigd({"--log-level", "loud", "--check-config"}, tmp_.path()).code, 2);
}

TEST_F(Rigd, CheckConfigValidatesOnlyAndNamesTheBadField) {
  nlohmann::json j = test::SmallSimConfigJson(SpoolDir());
  const std::string good = WriteConfig(j);
  Result r = RunRigd({"--config", good, "--check-config"}, tmp_.path());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(RunRigd({"--config", good, "--check-config", "--scan", "nope"}, tmp_.path()).code, 2);

  j["camera"]["width"] = -3;
  const std::string bad = WriteConfig(j, "bad.json");
  r = RunRigd({"--config", bad, "--scan", "default"}, tmp_.path());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("camera.width"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(SpoolDir())) << "a bad config must touch nothing";
  r = RunRigd({"--config", tmp_.path() + "/missing.json", "--check-config"}, tmp_.path());
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(SpoolDir()));
}

TEST_F(Rigd, AVirtualClockIsRefusedWithRealDevices) {
  // The Pi's config names gpiod lines and a V4L2 camera: time jumping forward would send the
  // step pulses back to back. Refused before anything opens.
  Result r = RunRigd({"--config", ER_SOURCE_DIR "/rig-config/pi-stepper.json", "--clock", "virtual",
                      "--scan", "default", "--spool", SpoolDir()},
                     tmp_.path());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("$.lines.step (gpiod)"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(SpoolDir()));
  const std::string sim = WriteConfig(test::SmallSimConfigJson(SpoolDir()));
  EXPECT_EQ(RunRigd({"--config", sim, "--clock", "virtual", "--check-config"}, tmp_.path()).code, 0);
}

TEST_F(Rigd, AHostWithAPortIsABadArgument) {
  const std::string cfg = WriteConfig(test::SmallSimConfigJson(SpoolDir()));
  Result r = RunRigd({"--config", cfg, "--host", "127.0.0.1:7700", "--check-config"}, tmp_.path());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--port"), std::string::npos) << r.output;
  EXPECT_EQ(RunRigd({"--config", cfg, "--host", "::1", "--check-config"}, tmp_.path()).code, 0);
}

TEST_F(Rigd, ScanOnVirtualClockStreamsEveryMessageOnce) {
  TestHost host({});
  const std::string cfg = WriteConfig(test::SmallSimConfigJson(SpoolDir()));
  Result r = RunRigd({"--config", cfg, "--scan", "default", "--clock", "virtual", "--port",
                      std::to_string(host.port()), "--drain-timeout", "20"},
                     tmp_.path());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("range 3, colour 6"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("spool pending 0"), std::string::npos) << r.output;
  std::lock_guard<std::mutex> lock(host.mu_);
  int frames = 0, starts = 0, ends = 0, attachments = 0;
  for (const auto& [key, m] : host.stored) {
    EXPECT_EQ(host.received.at(key), 1) << "seq " << key.second;
    frames += m.type == MessageType::kFrame;
    starts += m.type == MessageType::kSessionStart;
    ends += m.type == MessageType::kSessionEnd;
    attachments += m.type == MessageType::kAttachment;
  }
  EXPECT_EQ(starts, 1);
  EXPECT_EQ(frames, 9);
  EXPECT_EQ(ends, 1);
  EXPECT_GE(attachments, 1);
  EXPECT_TRUE(fs::is_empty(SpoolDir())) << "acknowledged session left in the spool";
}

TEST_F(Rigd, ARestartSendsWhatTheAbsentHostMissedFirst) {
  const unsigned short port = TestHost::FreePort();
  const std::string cfg = WriteConfig(test::SmallSimConfigJson(SpoolDir()));
  const std::vector<std::string> common = {"--config", cfg, "--clock", "virtual", "--port",
                                           std::to_string(port)};
  auto args = common;
  args.insert(args.end(), {"--scan", "default", "--drain-timeout", "0.2"});
  Result first = RunRigd(args, tmp_.path());
  ASSERT_EQ(first.code, 0) << "an absent host is not an error\n" << first.output;
  EXPECT_EQ(first.output.find("spool pending 0"), std::string::npos) << first.output;

  TestHost::Options ho;
  ho.port = port;
  TestHost host(ho);
  args = common;
  args.insert(args.end(), {"--scan", "two-lights", "--drain-timeout", "20"});
  Result second = RunRigd(args, tmp_.path());
  ASSERT_EQ(second.code, 0) << second.output;
  EXPECT_NE(second.output.find("spool pending 0"), std::string::npos) << second.output;
  std::lock_guard<std::mutex> lock(host.mu_);
  std::map<std::string, std::string> status;  // session -> its end's status
  std::map<std::string, int> messages;
  for (const auto& [key, m] : host.stored) {
    EXPECT_EQ(host.received.at(key), 1);
    ++messages[key.first];
    if (m.type == MessageType::kSessionEnd) status[key.first] = m.tag["status"];
  }
  ASSERT_EQ(status.size(), 2u) << "both sessions must arrive whole";
  for (const auto& [sid, st] : status) EXPECT_EQ(st, "complete") << sid;
  std::string left_over;  // the first run's session, found by its profile
  for (const auto& [key, m] : host.stored) {
    if (m.type == MessageType::kSessionEnd) {
      EXPECT_EQ(m.tag["messages"], messages[key.first]);
    }
    if (m.type == MessageType::kSessionStart && m.tag["profile"] == "default") left_over = key.first;
  }
  ASSERT_FALSE(left_over.empty());
  // Older session first, each in seq order.
  const std::size_t n_old = static_cast<std::size_t>(messages[left_over]);
  ASSERT_EQ(host.order.size(), host.stored.size());
  for (std::size_t i = 0; i < host.order.size(); ++i) {
    EXPECT_EQ(host.order[i].first == left_over, i < n_old) << i;
    EXPECT_EQ(host.order[i].second, i < n_old ? i : i - n_old) << i;
  }
}

TEST_F(Rigd, SigtermMidScanAbortsWithExitCode3) {
  TestHost host({});
  const std::string cfg = WriteConfig(test::SmallSimConfigJson(SpoolDir()));
  const std::string log = tmp_.path() + "/term.log";
  // The real clock: 40 stops take many seconds, so the signal lands mid-scan.
  pid_t pid = Spawn({"--config", cfg, "--scan", "long", "--port", std::to_string(host.port()),
                     "--drain-timeout", "5"},
                    log);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(host.WaitFor(
      [&] {
        int frames = 0;
        for (const auto& [k, m] : host.stored) frames += m.type == MessageType::kFrame;
        return frames >= 2;
      },
      30));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  const int code = Wait(pid);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string out;
  (void)ReadFile(log, out);
  EXPECT_EQ(code, 3) << out;
  EXPECT_LT(secs, 5.0) << "abort must be prompt";
  EXPECT_NE(out.find("aborted"), std::string::npos) << out;
  // The partial session is complete on disk: start, frames, attachments and an "aborted" end,
  // either delivered or still in the spool for the next start.
  auto spool = test::OpenSpool(SpoolDir());
  ASSERT_TRUE(spool);
  std::lock_guard<std::mutex> lock(host.mu_);
  bool end_seen = false;
  for (const auto& [k, m] : host.stored)
    if (m.type == MessageType::kSessionEnd) end_seen = m.tag["status"] == "aborted";
  for (const SpoolEntry& e : spool->Pending()) {
    std::vector<std::uint8_t> bytes;
    Message m;
    ASSERT_TRUE(spool->Read(e, bytes, &m).ok());
    if (m.type == MessageType::kSessionEnd) end_seen = m.tag["status"] == "aborted";
  }
  EXPECT_TRUE(end_seen);
}

}  // namespace
}  // namespace er
