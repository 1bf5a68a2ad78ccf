// etex demo: a Receiver on 127.0.0.1:<free port> in this process, the simulated rig (rigd, from
// the folder of this etex binary) scanning against it, then the summary of the new capture.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "common/dataset.h"
#include "common/log.h"
#include "host/exe/commands.h"
#include "host/info/info.h"
#include "host/receive/receiver.h"

extern char** environ;

namespace er {
namespace fs = std::filesystem;
namespace {

struct DemoOptions {
  std::string out = "out";                     // dataset root (the rig's spool goes to <out>/spool)
  std::string config = "rig-config/sim.json";  // rig-config for rigd
  std::string profile = "default";             // scan profile rigd runs
  std::string clock = "real";                  // rigd's clock: real | virtual
  std::string rigd;                            // rigd binary; empty: next to this etex
  double timeout_s = 600;                      // rigd still running after this: SIGTERM
};

// What the receiver thread reports to the main thread.
struct Shared {
  std::mutex mu;
  std::condition_variable cv;
  std::uint16_t port = 0;
  bool finished = false;
  Status status;
  std::vector<SessionEndEvent> ended;
};

std::string RigdNextToMe() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("rigd") : (self.parent_path() / "rigd").string();
}

// Runs rigd and waits for it; returns its exit code, or -1 when it could not be started.
int RunRigd(const std::vector<std::string>& args, double timeout_s, Shared& shared) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (int rc = posix_spawn(&pid, args[0].c_str(), nullptr, nullptr, argv.data(), environ);
      rc != 0) {
    std::fprintf(stderr, "etex demo: cannot start %s: %s\n", args[0].c_str(), std::strerror(rc));
    return -1;
  }
  Log("demo")->info("started rigd (pid {})", pid);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool terminated = false;
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      std::fprintf(stderr, "etex demo: rigd ended by signal %d\n", WTERMSIG(status));
      return 128 + WTERMSIG(status);
    }
    if (r < 0 && errno != EINTR) return -1;
    bool receiver_died = false;
    {
      std::lock_guard<std::mutex> lock(shared.mu);
      receiver_died = shared.finished;
    }
    if (!terminated && (receiver_died || std::chrono::steady_clock::now() > deadline)) {
      std::fprintf(stderr, "etex demo: %s; stopping rigd\n",
                   receiver_died ? "the receiver stopped" : "rigd ran past --timeout");
      kill(pid, SIGTERM);  // only the child this demo started
      terminated = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace

int RunDemo(int argc, char** argv) {
  DemoOptions o;
  std::string log_level = "info";
  CLI::App app{"Run a scan on the simulated rig end to end: a receiver in this process, rigd "
               "(found next to etex) streaming to it, then the summary of the capture. Exit 0 "
               "when rigd succeeded and the capture is sound and complete.",
               "etex demo"};
  app.add_option("--out", o.out, "dataset root; rigd spools to <out>/spool")
      ->capture_default_str();
  app.add_option("--config", o.config, "rig-config for rigd")->capture_default_str();
  app.add_option("--profile", o.profile, "scan profile to run")->capture_default_str();
  app.add_option("--clock", o.clock, "rigd's clock")
      ->capture_default_str()
      ->check(CLI::IsMember({"real", "virtual"}));
  app.add_option("--rigd", o.rigd, "the rigd binary (default: next to this etex)");
  app.add_option("--timeout", o.timeout_s, "stop rigd after this many seconds")
      ->capture_default_str()
      ->check(Positive());
  auto* log_opt = app.add_option("--log-level", log_level,
                                 "log level for etex and rigd (trace|debug|info|warn|error)")
                      ->capture_default_str();
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  if (!ApplyLogLevel(log_level)) return kExitUsage;
  if (!fs::exists(o.config)) {
    std::fprintf(stderr, "etex demo: --config %s: no such file\n", o.config.c_str());
    return kExitUsage;
  }
  if (o.rigd.empty()) o.rigd = RigdNextToMe();
  if (::access(o.rigd.c_str(), X_OK) != 0) {
    std::fprintf(stderr, "etex demo: rigd not found at %s (build it, or pass --rigd)\n",
                 o.rigd.c_str());
    return kExitUsage;
  }

  Shared shared;
  ReceiverOptions ro;
  ro.listen = "127.0.0.1:0";
  ro.out_dir = o.out;
  ro.stop_on_signals = true;
  ro.on_listening = [&shared](std::uint16_t port) {
    std::lock_guard<std::mutex> lock(shared.mu);
    shared.port = port;
    shared.cv.notify_all();
  };
  ro.on_session_end = [&shared](const SessionEndEvent& e) {
    std::lock_guard<std::mutex> lock(shared.mu);
    shared.ended.push_back(e);
  };
  Receiver receiver(ro);
  std::thread rx([&] {
    Status s = receiver.Run();
    std::lock_guard<std::mutex> lock(shared.mu);
    shared.status = s;
    shared.finished = true;
    shared.cv.notify_all();
  });
  std::uint16_t port = 0;
  {
    std::unique_lock<std::mutex> lock(shared.mu);
    shared.cv.wait_for(lock, std::chrono::seconds(10),
                       [&] { return shared.port != 0 || shared.finished; });
    port = shared.port;
  }
  if (port == 0) {
    receiver.Stop();
    rx.join();
    std::fprintf(stderr, "etex demo: the receiver did not start: %s\n",
                 shared.status.ToString().c_str());
    return kExitProblems;
  }

  std::vector<std::string> args = {o.rigd,   "--config", o.config, "--scan", o.profile,
                                   "--host", "127.0.0.1", "--port", std::to_string(port),
                                   "--spool", (fs::path(o.out) / "spool").string(),
                                   "--clock", o.clock};
  if (log_opt->count() > 0) {
    args.push_back("--log-level");
    args.push_back(log_level);
  }
  const int rigd_rc = RunRigd(args, o.timeout_s, shared);
  receiver.Stop();
  rx.join();

  if (!shared.status.ok())
    std::fprintf(stderr, "etex demo: receiver: %s\n", shared.status.ToString().c_str());
  if (rigd_rc != 0) std::fprintf(stderr, "etex demo: rigd exited with code %d\n", rigd_rc);
  if (shared.ended.empty()) {
    std::fprintf(stderr, "etex demo: no session ended, so there is no capture to show\n");
    return kExitProblems;
  }
  // The new session ends last; sessions left in the spool by earlier runs are resent first.
  std::string dir = shared.ended.back().session_dir;
  for (const SessionEndEvent& e : shared.ended)
    if (!e.duplicate) dir = e.session_dir;
  Dataset d;
  if (Status s = OpenDataset(dir, d); !s.ok()) {
    std::fprintf(stderr, "etex demo: %s\n", s.message().c_str());
    return kExitProblems;
  }
  const InfoReport report = BuildInfo(d);
  std::printf("%s", FormatInfo(report).c_str());
  std::error_code ec;
  const fs::path abs = fs::absolute(dir, ec);
  std::printf("dataset: %s\n", (ec ? fs::path(dir) : abs.lexically_normal()).c_str());
  return rigd_rc == 0 && shared.status.ok() && report.ExitCode() == 0 ? kExitOk : kExitProblems;
}

}  // namespace er
