#pragma once
// A simulated GPIO chip: lines by offset. Outputs notify listeners (the simulated table counts
// STEP pulses; the scene sees lights and the laser); inputs are driven by the simulated world
// (index sensor) or by tests (button presses).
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
  // Called on every Set() of the output at `offset`, in the setter's thread.
  void Listen(int offset, Listener fn);
  bool OutputValue(int offset) const;

  // Drives an input line at time t (queues an edge when the value changes).
  void DriveInput(int offset, bool value, Nanos t);
  bool InputValue(int offset) const;

  std::unique_ptr<DigitalOutput> OpenOutput(int offset, const std::string& name);
  std::unique_ptr<DigitalInput> OpenInput(int offset, const std::string& name);

  Clock& clock() { return clock_; }
  const std::string& name() const { return name_; }

 private:
  friend class SimOutput;
  friend class SimInput;
  void SetOutput(int offset, bool value);
  // Pops the next edge of an input; waits in real time up to `timeout` of clock time when the
  // clock is real, returns kTimeout at once (after advancing the clock) when it is virtual.
  Status NextEdge(int offset, Nanos timeout, Edge& out);

  std::string name_;
  Clock& clock_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<int, bool> outputs_;
  std::map<int, bool> inputs_;
  std::map<int, std::deque<Edge>> edges_;
  std::map<int, std::vector<Listener>> listeners_;
};

}  // namespace er::hal::sim
