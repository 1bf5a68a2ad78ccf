#pragma once
// A GRBL 1.1 motion board simulated behind a pseudo-terminal: the driver opens SlavePath() with
// the real serial backend (libserial), so the bytes cross real termios on both ends. The board
// runs on its own thread in real time: banner on reset, `$$`, `$#`, `$H`, `$X`, G0/G1 moves on
// one rotary axis at constant speed with `<Run|...>` / `<Idle|...>` status, G4 dwell (its `ok`
// waits for an empty planner, as GRBL's does), `ok` / `error:N` / `ALARM:N`, feed hold and soft
// reset. Faults are injected on the wire (byte loss, garbled lines), as silence, or as an alarm.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/status.h"

namespace er::hal::sim {

struct GrblSimOptions {
  std::string version = "1.1h";        // printed in the banner
  int axis = 0;                        // index of the simulated axis (0 = X)
  double steps_per_unit = 8.888889;    // $100 (+axis): 200 x 16 steps per 360 units
  double max_rate = 36000.0;           // $110 (+axis), units/min; also the G0 speed
  double accel = 1000.0;               // $120 (+axis), units/s^2 (reported; motion is constant speed)
  bool homing_enabled = false;         // $22: boots alarmed, `$H` allowed
  double homing_ms = 50.0;             // duration of a `$H` cycle
  double start_position = 0.0;         // machine position of the axis at power-on (units)
  double home_position = 0.0;          // machine position after `$H`
  double g54 = 0.0;                    // G54 work offset of the axis, reported by `$#` and WCO
  // Faults.
  double drop_probability = 0.0;       // each byte, either direction, is lost with this probability
  double garble_probability = 0.0;     // each line sent is damaged (1-3 bytes replaced)
  int silent_after_lines = -1;         // stops answering after this many received lines; -1: never
  int silent_after_moves = -1;         // stops answering once this many moves completed; -1: never
                                       // (unlike lines, independent of how many resends the link
                                       // needed first)
  int alarm_after_moves = -1;          // after this many completed moves the next one raises
                                       // ALARM:alarm_code halfway; -1: never
  int alarm_code = 1;                  // 1 = hard limit
  std::uint64_t seed = 1;              // fault injection is reproducible per seed
  Status Check() const;
};

// "sim:grbl" or "sim:grbl?drop=0.01&garble=0.05&silent_after=40&silent_after_moves=3&alarm_after=5&alarm=1&homing=1
// &seed=7" (the port string of a rig-config). Keys set the fields above; unknown keys are errors.
Status ParseGrblSimSpec(const std::string& spec, GrblSimOptions& out);
bool IsGrblSimSpec(const std::string& port);

class GrblSim {
 public:
  static Status Start(const GrblSimOptions& options, std::unique_ptr<GrblSim>& out);
  ~GrblSim();
  GrblSim(const GrblSim&) = delete;
  GrblSim& operator=(const GrblSim&) = delete;

  // The tty path a serial backend opens, e.g. "/dev/pts/7".
  const std::string& SlavePath() const { return slave_path_; }
  // The true machine position of the axis now (units).
  double Position() const;

  struct Counters {
    int lines_received = 0;
    int moves_completed = 0;
    int bytes_dropped = 0;
    int lines_garbled = 0;
    int resets = 0;
    bool silent = false;
    bool alarmed = false;
  };
  Counters GetCounters() const;
  // Goes silent (or speaks again) at once.
  void SetSilent(bool silent);
  // Goes silent once `more` further lines have arrived.
  void SilenceAfterLines(int more);

  struct Impl;

 private:
  GrblSim() = default;
  void Run();
  std::unique_ptr<Impl> impl_;
  std::string slave_path_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace er::hal::sim
