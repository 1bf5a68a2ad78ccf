// gpiod_line.h over the libgpiod 2 C++ bindings (Debian 13, Raspberry Pi OS trixie): a chip is
// opened by path only, lines are requested through chip::prepare_request() and driven through
// the line_request by offset, edges come through an edge_event_buffer. Built instead of
// gpiod_line.cpp when pkg-config finds libgpiodcxx 2 (hal/CMakeLists.txt).
#include "hal/gpiod/gpiod_line.h"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <optional>
#include <system_error>
#include <vector>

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

// The GPIO chips' device nodes, in name order.
std::vector<std::filesystem::path> ChipNodes() {
  std::vector<std::filesystem::path> nodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec))
    if (e.path().filename().string().rfind("gpiochip", 0) == 0) nodes.push_back(e.path());
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

// A chip and the offset of the configured line on it.
struct Found {
  std::optional<::gpiod::chip> chip;
  unsigned offset = 0;
};

// A line by name on any chip: the first chip that has it.
Status FindNamedLineAnywhere(const std::string& name, Found& out) {
  for (const auto& node : ChipNodes()) {
    ::gpiod::chip chip(node);
    const int offset = chip.get_line_offset_from_name(name);
    if (offset >= 0) {
      out.chip.emplace(std::move(chip));
      out.offset = static_cast<unsigned>(offset);
      return Status::Ok();
    }
  }
  return {Code::kNotFound, "no chip has a line named \"" + name + "\""};
}

Status OpenChip(const gpiod_backend::ChipLocation& loc, std::optional<::gpiod::chip>& out) {
  if (loc.how == gpiod_backend::ChipLookup::kPath) {
    out.emplace(loc.device);
    return Status::Ok();
  }
  for (const auto& node : ChipNodes()) {
    ::gpiod::chip chip(node);
    if (chip.get_info().label() == loc.device) {
      out.emplace(std::move(chip));
      return Status::Ok();
    }
  }
  return {Code::kNotFound, "no chip labelled \"" + loc.device + "\""};
}

Status FindLine(const LineConfig& config, Found& out) {
  return Guard(DescribeLine(config), [&]() -> Status {
    if (config.chip.empty() && !config.line_name.empty())
      return FindNamedLineAnywhere(config.line_name, out);
    ER_RETURN_IF_ERROR(OpenChip(gpiod_backend::ResolveChip(config.chip), out.chip));
    const ::gpiod::chip_info info = out.chip->get_info();
    if (!config.line_name.empty()) {
      const int offset = out.chip->get_line_offset_from_name(config.line_name);
      if (offset < 0) return {Code::kNotFound, "no such line"};
      out.offset = static_cast<unsigned>(offset);
    } else if (config.offset < 0 || static_cast<std::size_t>(config.offset) >= info.num_lines()) {
      return {Code::kNotFound, "chip " + info.name() + " has only " +
                                   std::to_string(info.num_lines()) + " lines"};
    } else {
      out.offset = static_cast<unsigned>(config.offset);
    }
    return Status::Ok();
  });
}

::gpiod::line_settings ToSettings(const gpiod_backend::LineRequestSpec& spec) {
  using gpiod_backend::LineBias;
  ::gpiod::line_settings s;
  s.set_active_low(spec.active_low);
  if (spec.output) {
    s.set_direction(::gpiod::line::direction::OUTPUT);
    s.set_output_value(::gpiod::line::value::INACTIVE);
    return s;
  }
  s.set_direction(::gpiod::line::direction::INPUT);
  s.set_edge_detection(::gpiod::line::edge::BOTH);
  s.set_event_clock(::gpiod::line::clock::MONOTONIC);
  switch (spec.bias) {
    case LineBias::kPullUp: s.set_bias(::gpiod::line::bias::PULL_UP); break;
    case LineBias::kPullDown: s.set_bias(::gpiod::line::bias::PULL_DOWN); break;
    case LineBias::kDisabled: s.set_bias(::gpiod::line::bias::DISABLED); break;
    case LineBias::kAsIs: break;
  }
  return s;
}

// A requested line, released when its owner goes: what an output and an input both hold. The
// request keeps its own file descriptor, so the chip may close once the line is requested.
struct HeldLine {
  HeldLine(std::string k, LineConfig c, ::gpiod::line_request r, unsigned o)
      : key(std::move(k)), config(std::move(c)), request(std::move(r)), offset(o) {}
  HeldLine(const HeldLine&) = delete;
  HeldLine& operator=(const HeldLine&) = delete;
  ~HeldLine() {
    try {
      request.release();
    } catch (...) {  // releasing on the way out: nothing useful to report
    }
  }
  std::string key;
  LineConfig config;
  ::gpiod::line_request request;
  unsigned offset;
};

class GpiodOutput final : public DigitalOutput {
 public:
  GpiodOutput(std::string key, LineConfig config, ::gpiod::line_request r, unsigned offset)
      : held_(std::move(key), std::move(config), std::move(r), offset) {}
  Status Set(bool value) override {
    return Guard(DescribeLine(held_.config) + " set", [&] {
      held_.request.set_value(held_.offset,
                              value ? ::gpiod::line::value::ACTIVE : ::gpiod::line::value::INACTIVE);
      return Status::Ok();
    });
  }
  std::string Name() const override { return held_.key; }

 private:
  HeldLine held_;
};

class GpiodInput final : public DigitalInput {
 public:
  GpiodInput(std::string key, LineConfig config, ::gpiod::line_request r, unsigned offset)
      : held_(std::move(key), std::move(config), std::move(r), offset), events_(1) {}
  Status Read(bool& value) override {
    return Guard(DescribeLine(held_.config) + " read", [&] {
      value = held_.request.get_value(held_.offset) == ::gpiod::line::value::ACTIVE;
      return Status::Ok();
    });
  }
  Status WaitEdge(Nanos timeout, Edge& out) override {
    return Guard(DescribeLine(held_.config) + " wait edge", [&]() -> Status {
      if (!held_.request.wait_edge_events(std::chrono::nanoseconds(timeout < 0 ? 0 : timeout)))
        return {Code::kTimeout, "no edge in " + std::to_string(ToMs(timeout)) + " ms"};
      if (held_.request.read_edge_events(events_, 1) == 0)
        return {Code::kTimeout, "no edge in " + std::to_string(ToMs(timeout)) + " ms"};
      const ::gpiod::edge_event& ev = events_.get_event(0);
      out.rising = ev.type() == ::gpiod::edge_event::event_type::RISING_EDGE;
      // Requested on CLOCK_MONOTONIC; the check stays for kernels that ignore the request.
      out.timestamp = gpiod_backend::EventTimeToMonotonic(
          static_cast<Nanos>(ev.timestamp_ns().ns()), ClockNs(CLOCK_MONOTONIC),
          ClockNs(CLOCK_REALTIME));
      return Status::Ok();
    });
  }
  std::string Name() const override { return held_.key; }

 private:
  HeldLine held_;
  ::gpiod::edge_event_buffer events_;
};

Status Request(const LineConfig& config, std::optional<::gpiod::line_request>& request,
               unsigned& offset) {
  Found found;
  ER_RETURN_IF_ERROR(FindLine(config, found));
  offset = found.offset;
  return Guard(DescribeLine(config) + " request", [&] {
    const gpiod_backend::LineRequestSpec spec = gpiod_backend::MakeLineRequest(config, kConsumer);
    request.emplace(found.chip->prepare_request()
                        .set_consumer(spec.consumer)
                        .add_line_settings(found.offset, ToSettings(spec))
                        .do_request());
    return Status::Ok();
  });
}

}  // namespace

Status OpenGpiodOutput(const std::string& key, const LineConfig& config,
                       std::unique_ptr<DigitalOutput>& out) {
  if (config.direction != "output")
    return {Code::kInvalidArgument, "line " + key + " is configured as an " + config.direction};
  std::optional<::gpiod::line_request> request;
  unsigned offset = 0;
  ER_RETURN_IF_ERROR(Request(config, request, offset));
  out = std::make_unique<GpiodOutput>(key, config, std::move(*request), offset);
  return Status::Ok();
}

Status OpenGpiodInput(const std::string& key, const LineConfig& config,
                      std::unique_ptr<DigitalInput>& out) {
  if (config.direction != "input")
    return {Code::kInvalidArgument, "line " + key + " is configured as an " + config.direction};
  std::optional<::gpiod::line_request> request;
  unsigned offset = 0;
  ER_RETURN_IF_ERROR(Request(config, request, offset));
  out = std::make_unique<GpiodInput>(key, config, std::move(*request), offset);
  return Status::Ok();
}

}  // namespace er::hal
