// The host end of the guest's second UART: runs the GRBL simulator (hal/sim/grbl_sim.h) on a
// pseudo-terminal, prints the slave's path on stdout for QEMU's -serial, and serves until stdin
// closes or SIGTERM; then writes the board's counters to the file given by --stats.
// Usage: grbl_sim_host SPEC [--stats FILE]     SPEC as a rig-config port, e.g. "sim:grbl?drop=0.01"
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "hal/sim/grbl_sim.h"

namespace {
volatile sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0) {
    std::fprintf(stderr, "usage: grbl_sim_host SPEC [--stats FILE]   e.g. sim:grbl?drop=0.01\n");
    return argc < 2 ? 2 : 0;
  }
  std::string stats_path;
  if (argc >= 4 && std::strcmp(argv[2], "--stats") == 0) stats_path = argv[3];
  er::hal::sim::GrblSimOptions o;
  if (er::Status s = er::hal::sim::ParseGrblSimSpec(argv[1], o); !s.ok()) {
    std::fprintf(stderr, "grbl_sim_host: %s\n", s.ToString().c_str());
    return 2;
  }
  std::unique_ptr<er::hal::sim::GrblSim> board;
  if (er::Status s = er::hal::sim::GrblSim::Start(o, board); !s.ok()) {
    std::fprintf(stderr, "grbl_sim_host: %s\n", s.ToString().c_str());
    return 1;
  }
  std::printf("%s\n", board->SlavePath().c_str());
  std::fflush(stdout);
  struct sigaction sa {};
  sa.sa_handler = OnSignal;  // no SA_RESTART: the blocking read below must return on a signal
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  char c;
  while (!g_stop) {
    const ssize_t n = read(STDIN_FILENO, &c, 1);  // blocks; EOF (n == 0) ends the run
    if (n == 0) break;
    if (n < 0 && errno != EINTR) break;
  }
  const auto k = board->GetCounters();
  if (!stats_path.empty()) {
    std::ofstream f(stats_path);
    f << "{\"lines_received\": " << k.lines_received << ", \"moves_completed\": " << k.moves_completed
      << ", \"bytes_dropped\": " << k.bytes_dropped << ", \"lines_garbled\": " << k.lines_garbled
      << ", \"resets\": " << k.resets << ", \"silent\": " << (k.silent ? "true" : "false")
      << ", \"alarmed\": " << (k.alarmed ? "true" : "false") << ", \"position\": " << board->Position()
      << "}\n";
  }
  return 0;
}
