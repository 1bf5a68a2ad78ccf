#include "hal/gpiod/gpiod_line.h"

#include <time.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include <gpiod.hpp>

#include "hal/gpiod/gpiod_request.h"

namespace er::hal {
namespace {

using gpiod_backend::DescribeLine;

constexpr const char* kConsumer = "eigenrig";

Nanos ClockNs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<Nanos>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

// The one place the bindings' exceptions turn into Statuses.
template <class Fn>
Status Guard(const std::string& what, Fn&& fn) {
  try {
    return fn();
  } catch (const std::system_error& e) {
    const int err = e.code().value();
    const Code code = (err == ENOENT || err == ENODEV) ? Code::kNotFound : Code::kIo;
    return {code, what + ": " + e.what() + " (errno " + std::to_string(err) + ")"};
  } catch (const std::exception& e) {
    return {Code::kIo, what + ": " + e.what()};
  }
}

// Opens the chip and finds the line; the line object keeps the chip open.
Status FindLine(const LineConfig& config, ::gpiod::line& out) {
  return Guard(DescribeLine(config), [&]() -> Status {
    if (config.chip.empty() && !config.line_name.empty()) {
      out = ::gpiod::find_line(config.line_name);
    } else {
      const gpiod_backend::ChipLocation loc = gpiod_backend::ResolveChip(config.chip);
      ::gpiod::chip chip(loc.device, loc.how == gpiod_backend::ChipLookup::kPath
                                         ? ::gpiod::chip::OPEN_BY_PATH
                                         : ::gpiod::chip::OPEN_BY_LABEL);
      if (!config.line_name.empty()) {
        out = chip.find_line(config.line_name);
      } else if (config.offset >= static_cast<int>(chip.num_lines())) {
        return {Code::kNotFound, "chip " + chip.name() + " has only " +
                                     std::to_string(chip.num_lines()) + " lines"};
      } else {
        out = chip.get_line(static_cast<unsigned>(config.offset));
      }
    }
    if (!out) return {Code::kNotFound, "no such line"};
    return Status::Ok();
  });
}

// A requested line, released when its owner goes: what an output and an input both hold.
struct HeldLine {
  HeldLine(std::string k, LineConfig c, ::gpiod::line l)
      : key(std::move(k)), config(std::move(c)), line(std::move(l)) {}
  HeldLine(const HeldLine&) = delete;
  HeldLine& operator=(const HeldLine&) = delete;
  ~HeldLine() {
    try {
      line.release();
    } catch (...) {  // releasing on the way out: nothing useful to report
    }
  }
  std::string key;
  LineConfig config;
  ::gpiod::line line;
};

class GpiodOutput final : public DigitalOutput {
 public:
  GpiodOutput(std::string key, LineConfig config, ::gpiod::line line)
      : held_(std::move(key), std::move(config), std::move(line)) {}
  Status Set(bool value) override {
    return Guard(DescribeLine(held_.config) + " set", [&] {
      held_.line.set_value(value ? 1 : 0);
      return Status::Ok();
    });
  }
  std::string Name() const override { return held_.key; }

 private:
  HeldLine held_;
};

class GpiodInput final : public DigitalInput {
 public:
  GpiodInput(std::string key, LineConfig config, ::gpiod::line line)
      : held_(std::move(key), std::move(config), std::move(line)) {}
  Status Read(bool& value) override {
    return Guard(DescribeLine(held_.config) + " read", [&] {
      value = held_.line.get_value() != 0;
      return Status::Ok();
    });
  }
  Status WaitEdge(Nanos timeout, Edge& out) override {
    return Guard(DescribeLine(held_.config) + " wait edge", [&]() -> Status {
      if (!held_.line.event_wait(std::chrono::nanoseconds(timeout < 0 ? 0 : timeout)))
        return {Code::kTimeout, "no edge in " + std::to_string(ToMs(timeout)) + " ms"};
      const ::gpiod::line_event ev = held_.line.event_read();
      out.rising = ev.event_type == ::gpiod::line_event::RISING_EDGE;
      out.timestamp = gpiod_backend::EventTimeToMonotonic(
          static_cast<Nanos>(ev.timestamp.count()), ClockNs(CLOCK_MONOTONIC),
          ClockNs(CLOCK_REALTIME));
      return Status::Ok();
    });
  }
  std::string Name() const override { return held_.key; }

 private:
  HeldLine held_;
};

::gpiod::line_request ToRequest(const gpiod_backend::LineRequestSpec& spec) {
  using gpiod_backend::LineBias;
  ::gpiod::line_request req;
  req.consumer = spec.consumer;
  req.request_type = spec.output ? ::gpiod::line_request::DIRECTION_OUTPUT
                                 : ::gpiod::line_request::EVENT_BOTH_EDGES;
  if (spec.active_low) req.flags |= ::gpiod::line_request::FLAG_ACTIVE_LOW;
  if (spec.bias == LineBias::kPullUp) req.flags |= ::gpiod::line_request::FLAG_BIAS_PULL_UP;
  if (spec.bias == LineBias::kPullDown) req.flags |= ::gpiod::line_request::FLAG_BIAS_PULL_DOWN;
  if (spec.bias == LineBias::kDisabled) req.flags |= ::gpiod::line_request::FLAG_BIAS_DISABLE;
  return req;
}

Status Request(const LineConfig& config, ::gpiod::line& line) {
  ER_RETURN_IF_ERROR(FindLine(config, line));
  return Guard(DescribeLine(config) + " request", [&] {
    line.request(ToRequest(gpiod_backend::MakeLineRequest(config, kConsumer)), 0);
    return Status::Ok();
  });
}

}  // namespace

Status OpenGpiodOutput(const std::string& key, const LineConfig& config,
                       std::unique_ptr<DigitalOutput>& out) {
  if (config.direction != "output")
    return {Code::kInvalidArgument, "line " + key + " is configured as an " + config.direction};
  ::gpiod::line line;
  ER_RETURN_IF_ERROR(Request(config, line));
  out = std::make_unique<GpiodOutput>(key, config, std::move(line));
  return Status::Ok();
}

Status OpenGpiodInput(const std::string& key, const LineConfig& config,
                      std::unique_ptr<DigitalInput>& out) {
  if (config.direction != "input")
    return {Code::kInvalidArgument, "line " + key + " is configured as an " + config.direction};
  ::gpiod::line line;
  ER_RETURN_IF_ERROR(Request(config, line));
  out = std::make_unique<GpiodInput>(key, config, std::move(line));
  return Status::Ok();
}

}  // namespace er::hal
