#include "hal/sim/sim_gpio.h"

#include <algorithm>
#include <chrono>

namespace er::hal::sim {

class SimOutput final : public DigitalOutput {
 public:
  SimOutput(SimGpioChip& chip, int offset, std::string name, bool active_low)
      : chip_(chip), offset_(offset), name_(std::move(name)), active_low_(active_low) {}
  Status Set(bool value) override {
    chip_.SetOutput(offset_, value != active_low_);
    return Status::Ok();
  }
  std::string Name() const override { return name_; }

 private:
  SimGpioChip& chip_;
  int offset_;
  std::string name_;
  bool active_low_;
};

class SimInput final : public DigitalInput {
 public:
  SimInput(SimGpioChip& chip, int offset, std::string name, bool active_low)
      : chip_(chip), offset_(offset), name_(std::move(name)), active_low_(active_low) {}
  Status Read(bool& value) override {
    value = chip_.InputValue(offset_) != active_low_;
    return Status::Ok();
  }
  Status WaitEdge(Nanos timeout, Edge& out) override {
    ER_RETURN_IF_ERROR(chip_.NextEdge(offset_, timeout, out));
    out.rising = out.rising != active_low_;  // physical edge -> "became asserted"
    return Status::Ok();
  }
  std::string Name() const override { return name_; }

 private:
  SimGpioChip& chip_;
  int offset_;
  std::string name_;
  bool active_low_;
};

void SimGpioChip::Listen(int offset, Listener fn) {
  std::lock_guard<std::mutex> lock(mu_);
  listeners_[offset].push_back(std::move(fn));
}

bool SimGpioChip::OutputValue(int offset) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = outputs_.find(offset);
  return it != outputs_.end() && it->second;
}

void SimGpioChip::SetOutput(int offset, bool value) {
  std::vector<Listener> listeners;
  {
    std::lock_guard<std::mutex> lock(mu_);
    outputs_[offset] = value;
    auto it = listeners_.find(offset);
    if (it != listeners_.end()) listeners = it->second;
  }
  // Outside the lock: listeners drive inputs and read other outputs.
  const Nanos t = clock_.Now();
  for (auto& fn : listeners) fn(value, t);
}

void SimGpioChip::DriveInput(int offset, bool value, Nanos t) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto& changes = changes_[offset];
    // Changes are kept in time order; tests may queue a release before the clock reaches it.
    auto pos = std::upper_bound(changes.begin(), changes.end(), t,
                                [](Nanos a, const Change& c) { return a < c.t; });
    const bool before = pos == changes.begin() ? inputs_[offset] : std::prev(pos)->value;
    if (before == value) return;
    changes.insert(pos, Change{t, value});
    auto& edges = edges_[offset];
    auto epos = std::upper_bound(edges.begin(), edges.end(), t,
                                 [](Nanos a, const Edge& e) { return a < e.timestamp; });
    edges.insert(epos, Edge{value, t});
  }
  cv_.notify_all();
}

void SimGpioChip::InitInput(int offset, bool value) {
  std::lock_guard<std::mutex> lock(mu_);
  inputs_[offset] = value;
  changes_[offset].clear();
  edges_[offset].clear();
}

bool SimGpioChip::InputValueLocked(int offset, Nanos now) const {
  bool v = false;
  if (auto it = inputs_.find(offset); it != inputs_.end()) v = it->second;
  if (auto it = changes_.find(offset); it != changes_.end()) {
    for (const Change& c : it->second) {
      if (c.t > now) break;
      v = c.value;
    }
  }
  return v;
}

bool SimGpioChip::InputValue(int offset) const {
  std::lock_guard<std::mutex> lock(mu_);
  return InputValueLocked(offset, clock_.Now());
}

Status SimGpioChip::NextEdge(int offset, Nanos timeout, Edge& out) {
  const Nanos deadline = clock_.Now() + std::max<Nanos>(timeout, 0);
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    const Nanos now = clock_.Now();
    // Fold changes the clock has passed into the base level so the history stays short.
    auto& changes = changes_[offset];
    while (!changes.empty() && changes.front().t <= now) {
      inputs_[offset] = changes.front().value;
      changes.pop_front();
    }
    auto& edges = edges_[offset];
    Nanos wake = deadline;
    if (!edges.empty()) {
      if (edges.front().timestamp <= now) {
        out = edges.front();
        edges.pop_front();
        return Status::Ok();
      }
      wake = std::min(wake, edges.front().timestamp);
    }
    if (now >= deadline) return {Code::kTimeout, "no edge on " + name_ + " line " +
                                                     std::to_string(offset)};
    if (clock_.IsVirtual()) {
      // Nobody else moves virtual time for us: jump to the next event.
      lock.unlock();
      clock_.SleepUntil(wake);
      lock.lock();
    } else {
      cv_.wait_for(lock, std::chrono::nanoseconds(wake - now));
    }
  }
}

std::unique_ptr<DigitalOutput> SimGpioChip::OpenOutput(int offset, const std::string& name,
                                                       bool active_low) {
  return std::make_unique<SimOutput>(*this, offset, name, active_low);
}

std::unique_ptr<DigitalInput> SimGpioChip::OpenInput(int offset, const std::string& name,
                                                     bool active_low) {
  return std::make_unique<SimInput>(*this, offset, name, active_low);
}

}  // namespace er::hal::sim
