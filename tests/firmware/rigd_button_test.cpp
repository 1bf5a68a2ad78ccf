// rigd's event loop driven by the simulated rig's button (sim.button_presses on the real clock):
// without --scan, a short press runs the default profile; a long press during a scan aborts it,
// keeping the partial capture marked aborted. No host listens, so everything stays in the spool,
// where the test reads it back.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/atomic_file.h"
#include "test_host.h"
#include "test_rig.h"
#include "test_util.h"

extern char** environ;

namespace er {
namespace {

const std::string kRigd = std::string(ER_BIN_DIR) + "/rigd";

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct RigdRun {
  pid_t pid = -1;
  std::string log;
};

// Starts rigd waiting for its button, on the real clock (the scheduled presses need time to pass).
void Start(const test::TempDir& tmp, const nlohmann::json& config, RigdRun& run) {
  const std::string cfg = tmp.path() + "/rig.json";
  ASSERT_TRUE(WriteFileAtomic(cfg, config.dump()).ok());
  run.log = tmp.path() + "/rigd.log";
  std::vector<std::string> args = test::ProgramCommand(kRigd);
  args.insert(args.end(), {"--config", cfg, "--clock", "real", "--port",
                           std::to_string(test::TestHost::FreePort())});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, run.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  ASSERT_EQ(posix_spawn(&run.pid, args[0].c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
}

// Waits until the log shows `text` (or `seconds` pass), then stops rigd with SIGTERM.
bool WaitThenStop(RigdRun& run, const std::string& text, double seconds, int& exit_code) {
  const auto t0 = std::chrono::steady_clock::now();
  bool seen = false;
  while (!seen && std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    seen = ReadAll(run.log).find(text) != std::string::npos;
  }
  kill(run.pid, SIGTERM);
  int wstatus = 0;
  waitpid(run.pid, &wstatus, 0);
  exit_code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
  return seen;
}

// The session-end tags in the spool, in order.
std::vector<nlohmann::json> SessionEnds(const std::string& spool_dir) {
  std::vector<nlohmann::json> ends;
  std::unique_ptr<Spool> spool = test::OpenSpool(spool_dir);
  EXPECT_TRUE(spool);
  if (!spool) return ends;
  for (const SpoolEntry& e : spool->Pending()) {
    std::vector<std::uint8_t> bytes;
    Message m;
    EXPECT_TRUE(spool->Read(e, bytes, &m).ok());
    if (m.type == MessageType::kSessionEnd) ends.push_back(m.tag);
  }
  return ends;
}

TEST(RigdButton, ShortPressRunsTheDefaultProfileOnce) {
  if (!std::filesystem::exists(kRigd)) GTEST_SKIP() << kRigd << " is not built";
  test::TempDir tmp;
  nlohmann::json j = test::SmallSimConfigJson(tmp.path() + "/spool");
  // A bounce shorter than the debounce first (no press), then one short press.
  j["sim"]["button_presses"] = {{{"at_s", 0.5}, {"hold_s", 0.01}}, {{"at_s", 1.0}, {"hold_s", 0.2}}};
  RigdRun run;
  Start(tmp, j, run);
  if (HasFatalFailure()) return;
  int rc = -1;
  const bool done = WaitThenStop(run, "-> done", 60.0, rc);
  const std::string log = ReadAll(run.log);
  ASSERT_TRUE(done) << log;
  EXPECT_EQ(rc, 0) << log;
  const std::vector<nlohmann::json> ends = SessionEnds(tmp.path() + "/spool");
  ASSERT_EQ(ends.size(), 1u) << log;
  EXPECT_EQ(ends[0].value("status", ""), "complete") << ends[0].dump();
  EXPECT_EQ(ends[0]["frames"].value("range", -1), 3);
  EXPECT_EQ(ends[0]["frames"].value("colour", -1), 6);
}

TEST(RigdButton, LongPressMidScanAbortsAndKeepsThePartialCapture) {
  if (!std::filesystem::exists(kRigd)) GTEST_SKIP() << kRigd << " is not built";
  test::TempDir tmp;
  nlohmann::json j = test::SmallSimConfigJson(tmp.path() + "/spool");
  // The default profile is the 40-stop one here, so the long press lands mid-scan: the first
  // press starts it; the second is held past long_press_ms (1.5 s in sim.json).
  j["profiles"]["default"] = j["profiles"]["long"];
  j["sim"]["button_presses"] = {{{"at_s", 0.5}, {"hold_s", 0.2}}, {{"at_s", 2.0}, {"hold_s", 2.5}}};
  RigdRun run;
  Start(tmp, j, run);
  if (HasFatalFailure()) return;
  int rc = -1;
  const bool aborted = WaitThenStop(run, "-> aborted", 60.0, rc);
  const std::string log = ReadAll(run.log);
  ASSERT_TRUE(aborted) << log;
  EXPECT_NE(log.find("long press: aborting the scan"), std::string::npos) << log;
  EXPECT_EQ(rc, 0) << log;
  const std::vector<nlohmann::json> ends = SessionEnds(tmp.path() + "/spool");
  ASSERT_EQ(ends.size(), 1u) << log;
  EXPECT_EQ(ends[0].value("status", ""), "aborted") << ends[0].dump();
  const int colour = ends[0]["frames"].value("colour", -1);
  EXPECT_GT(colour, 0) << "frames before the press are kept";
  EXPECT_LT(colour, 40) << "the scan stopped early";
  std::printf("[ figures ] long press at 3.5 s: aborted after %d of 40 colour frames\n", colour);
}

}  // namespace
}  // namespace er
