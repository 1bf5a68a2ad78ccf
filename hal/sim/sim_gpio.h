#pragma once
// A simulated GPIO chip: lines by offset. Outputs notify listeners (the simulated table counts
// STEP pulses; the scene sees lights and the laser); inputs are driven by the simulated world
// (index sensor) or by tests (button presses).
//
// The chip holds physical levels, as a voltmeter on the pin would read them; the lines opened by
// OpenOutput/OpenInput translate to logical values with their active_low flag, as gpiod does.
// Edges carry a timestamp and are delivered once the clock reaches it, so tests may queue a
// whole press (with bounces) ahead of time on a VirtualClock and the result is deterministic.
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/clock.h"
#include "hal/digital_line.h"

namespace er::hal::sim {

class SimGpioChip {
 public:
  SimGpioChip(std::string name, Clock& clock) : name_(std::move(name)), clock_(clock) {}

  using Listener = std::function<void(bool value, Nanos t)>;
  // Called on every Set() of the output at `offset`, in the setter's thread, with the physical
  // level and the clock time. Listeners may call back into the chip (DriveInput, OutputValue).
  void Listen(int offset, Listener fn);
  // Physical level (false until first set).
  bool OutputValue(int offset) const;

  // Drives an input line's physical level at time t (queues an edge when the level changes).
  // t may lie in the future: Read() and WaitEdge() see the change once the clock reaches t.
  void DriveInput(int offset, bool value, Nanos t);
  // Sets an input's level without an edge (the level at power-on).
  void InitInput(int offset, bool value);
  // Physical level now (by the clock).
  bool InputValue(int offset) const;

  std::unique_ptr<DigitalOutput> OpenOutput(int offset, const std::string& name,
                                            bool active_low = false);
  std::unique_ptr<DigitalInput> OpenInput(int offset, const std::string& name,
                                          bool active_low = false);

  Clock& clock() { return clock_; }
  const std::string& name() const { return name_; }

 private:
  friend class SimOutput;
  friend class SimInput;
  struct Change {
    Nanos t = 0;
    bool value = false;
  };
  void SetOutput(int offset, bool value);
  bool InputValueLocked(int offset, Nanos now) const;
  // Pops the next edge of an input (physical `rising`) once the clock has reached it; waits in
  // real time up to `timeout` when the clock is real; when it is virtual, advances the clock to
  // the edge (if due within the timeout) or by the timeout and returns kTimeout.
  Status NextEdge(int offset, Nanos timeout, Edge& out);

  std::string name_;
  Clock& clock_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<int, bool> outputs_;
  std::map<int, bool> inputs_;                 // level before the first pending change
  std::map<int, std::deque<Change>> changes_;  // level changes not yet reached by the clock
  std::map<int, std::deque<Edge>> edges_;
  std::map<int, std::vector<Listener>> listeners_;
};

}  // namespace er::hal::sim
