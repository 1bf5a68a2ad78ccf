// The index-sensor emulator as a background process of the kernel-test guest (the scan group:
// rigd drives a stepper on gpio-sim lines and homes on this emulated index). Runs until SIGTERM
// or SIGINT, then prints one line of what it saw.
// Usage: guest_index_emu STEP_OFFSET DIR_OFFSET INDEX_OFFSET STEPS_PER_REV HALF_WIDTH START
//   all in whole steps; the index is asserted within HALF_WIDTH steps of 0 (mod STEPS_PER_REV);
//   the table starts at START.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "tests/kernel/guest/sensor_emulator.h"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: %s STEP DIR INDEX STEPS_PER_REV HALF_WIDTH START\n", argv[0]);
    return 2;
  }
  const auto chip = er::guest::SimChip();
  const int base = er::guest::SimChipBase();
  if (chip.empty() || base < 0) {
    std::fprintf(stderr, "index-emu: no gpio-sim chip labelled rig-bank0\n");
    return 1;
  }
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGINT, OnSignal);
  er::guest::SensorEmulator emu(chip, base + std::atoi(argv[1]), base + std::atoi(argv[2]),
                                std::atoi(argv[3]), std::atoll(argv[4]), std::atoll(argv[5]),
                                std::atoll(argv[6]));
  if (!emu.ok()) {
    std::fprintf(stderr, "index-emu: cannot set up the tracing instance %s\n",
                 er::guest::SensorEmulator::kInstance);
    return 1;
  }
  std::printf("index-emu: running\n");
  std::fflush(stdout);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  emu.Sync(2'000'000'000);
  std::printf("index-emu: %lld STEP edges, table at %lld steps, %d index changes, worst index "
              "latency %.1f ms\n",
              emu.Steps(), emu.Position(), emu.IndexChanges(), emu.WorstIndexLatencyMs());
  return 0;
}
