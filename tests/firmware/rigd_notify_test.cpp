// rigd under a systemd-like supervisor: NOTIFY_SOCKET points at a real unix datagram socket
// bound here; READY=1, STATUS= and WATCHDOG=1 (WATCHDOG_USEC set) must arrive, and SIGTERM gives
// STOPPING=1 and a clean exit.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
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

class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    ok_ = fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  bool ok() const { return ok_; }
  // One datagram, or "" after `ms` without one.
  std::string Receive(int ms) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, ms) <= 0) return "";
    char buf[4096];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool ok_ = false;
};

TEST(RigdSystemd, NotifiesReadyStatusWatchdogAndStopping) {
  if (!std::filesystem::exists(kRigd)) GTEST_SKIP() << kRigd << " is not built";
  test::TempDir tmp;
  test::TestHost host({});
  const std::string cfg = tmp.path() + "/rig.json";
  ASSERT_TRUE(WriteFileAtomic(cfg, test::SmallSimConfigJson(tmp.path() + "/spool").dump()).ok());
  // The socket path must fit sun_path (108 bytes).
  const std::string sock = tmp.path() + "/notify.sock";
  ASSERT_LT(sock.size(), 100u);
  NotifySocket ns(sock);
  ASSERT_TRUE(ns.ok()) << std::strerror(errno);

  std::vector<std::string> env = {"NOTIFY_SOCKET=" + sock, "WATCHDOG_USEC=300000"};
  for (char** e = environ; *e; ++e) {
    const std::string s = *e;
    if (s.rfind("NOTIFY_SOCKET=", 0) != 0 && s.rfind("WATCHDOG_", 0) != 0) env.push_back(s);
  }
  std::vector<char*> envp;
  for (auto& s : env) envp.push_back(s.data());
  envp.push_back(nullptr);
  // No --scan: rigd waits for the button, its event loop running, until the signal.
  std::vector<std::string> args = test::ProgramCommand(kRigd);
  args.insert(args.end(), {"--config", cfg, "--port", std::to_string(host.port())});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log = tmp.path() + "/rigd.log";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, args[0].c_str(), &fa, nullptr, argv.data(), envp.data()), 0);
  posix_spawn_file_actions_destroy(&fa);

  bool ready = false, status = false;
  int pings = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point first_ping, last_ping;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20) && pings < 4) {
    const std::string m = ns.Receive(500);
    ready = ready || m.find("READY=1") != std::string::npos;
    status = status || m.find("STATUS=idle") != std::string::npos;
    if (m.find("WATCHDOG=1") != std::string::npos) {
      last_ping = std::chrono::steady_clock::now();
      if (pings++ == 0) first_ping = last_ping;
    }
  }
  EXPECT_TRUE(ready);
  EXPECT_TRUE(status);
  ASSERT_GE(pings, 4);
  // Pinged at about half the 300 ms interval: well inside the watchdog.
  const double gap_ms =
      std::chrono::duration<double, std::milli>(last_ping - first_ping).count() / (pings - 1);
  EXPECT_LT(gap_ms, 300.0);
  EXPECT_GT(gap_ms, 100.0);

  ASSERT_EQ(kill(pid, SIGTERM), 0);
  bool stopping = false;
  for (int i = 0; i < 20 && !stopping; ++i)
    stopping = ns.Receive(250).find("STOPPING=1") != std::string::npos;
  int wstatus = 0;
  ASSERT_EQ(waitpid(pid, &wstatus, 0), pid);
  EXPECT_TRUE(stopping);
  EXPECT_TRUE(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0);
}

}  // namespace
}  // namespace er
