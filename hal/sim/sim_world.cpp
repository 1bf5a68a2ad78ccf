#include "hal/sim/sim_world.h"

#include <algorithm>

namespace er::hal::sim {
namespace {

std::string ChipName(const RigConfig& config) {
  for (const auto& [key, line] : config.lines)
    if (line.backend == "sim") return line.chip;
  return "sim0";
}

const LineConfig* SimLine(const RigConfig& config, const std::string& key) {
  auto it = config.lines.find(key);
  if (it == config.lines.end() || it->second.backend != "sim") return nullptr;
  return &it->second;
}

Status NotSimLine(const std::string& key) {
  return {Code::kNotFound, "$.lines." + key + ": no such sim line"};
}

}  // namespace

SimWorld::SimWorld(const RigConfig& cfg, Clock& clk)
    : config(cfg), clock(clk), chip(ChipName(cfg), clk), table(cfg, chip) {
  // Inputs start released (a pulled-up active-low button reads high); the table has already set
  // its index sensor from its angle.
  for (const auto& [key, line] : config.lines) {
    if (line.backend != "sim" || line.direction != "input" || key == config.turntable.index_line)
      continue;
    chip.InitInput(line.offset, line.active_low);
  }
  StartPerson();
  scene_status = MakeScene(config, scene);
  if (scene_status.ok() && !scene) scene_status = {Code::kFault, "sim: MakeScene made no scene"};
  // The scheduled presses, queued ahead on the chip's timeline (it keeps changes in time order),
  // timed from when the scene is built: building it takes seconds under emulation (qemu-user),
  // and a press timed from before would come before rigd listens for it.
  if (SimLine(config, config.button.line)) {
    const Nanos t0 = clock.Now();
    for (const SimConfig::ButtonPress& b : config.sim.button_presses) {
      const Nanos down = t0 + static_cast<Nanos>(b.at_s * 1e9);
      (void)DriveLine(config.button.line, true, down);
      (void)DriveLine(config.button.line, false, down + static_cast<Nanos>(b.hold_s * 1e9));
    }
  }
}

void SimWorld::StartPerson() {
  const LineConfig* led = SimLine(config, config.button.led_line);
  if ((!config.sim.board && config.sim.person.empty()) || !led || !SimLine(config, config.button.line)) return;
  const bool active_low = led->active_low;
  const Nanos press_after = static_cast<Nanos>((config.sim.board ? config.sim.board->press_after_s : 5.0) * 1e9);
  chip.Listen(led->offset, [this, active_low, press_after](bool level, Nanos t) {
    const bool on = level != active_low;
    const bool rising = on && !led_on_;
    led_on_ = on;
    if (!rising) return;
    const std::vector<Subject>& person = config.sim.person;
    const Subject next = person.empty() ? Subject::kBoard : person[std::min(requests_, person.size() - 1)];
    ++requests_;
    setup = next;
    if (next == Subject::kBoard) board_tilt = board_tilt + 1;
    (void)DriveLine(config.button.line, true, t + press_after);
    (void)DriveLine(config.button.line, false, t + press_after + 200 * kNsPerMs);
  });
}

Status SimWorld::Create(const RigConfig& config, Clock& clock, std::shared_ptr<SimWorld>& out) {
  auto world = std::make_shared<SimWorld>(config, clock);
  if (!world->scene_status.ok()) return world->scene_status.Prefixed("sim scene");
  out = std::move(world);
  return Status::Ok();
}

bool SimWorld::LineAsserted(const std::string& key) const {
  const LineConfig* line = SimLine(config, key);
  if (!line) return false;
  const bool level = line->direction == "input" ? chip.InputValue(line->offset)
                                                : chip.OutputValue(line->offset);
  return level != line->active_low;
}

bool SimWorld::LightOn(int light_id) const {
  for (const LightConfig& l : config.lights)
    if (l.id == light_id) return LineAsserted(l.line);
  return false;
}

bool SimWorld::LaserOn(const std::string& line) const { return LineAsserted(line); }

bool SimWorld::AnyLaserOn() const {
  for (const std::string& line : config.range_scanner.lasers)
    if (LineAsserted(line)) return true;
  for (const SimConfig::Laser& l : config.sim.lasers)
    if (LineAsserted(l.line)) return true;
  return false;
}

Status SimWorld::OpenOutput(const std::string& key, std::unique_ptr<DigitalOutput>& out) {
  const LineConfig* line = SimLine(config, key);
  if (!line) return NotSimLine(key);
  out = chip.OpenOutput(line->offset, key, line->active_low);
  return Status::Ok();
}

Status SimWorld::OpenInput(const std::string& key, std::unique_ptr<DigitalInput>& out) {
  const LineConfig* line = SimLine(config, key);
  if (!line) return NotSimLine(key);
  out = chip.OpenInput(line->offset, key, line->active_low);
  return Status::Ok();
}

Status SimWorld::DriveLine(const std::string& key, bool asserted, Nanos t) {
  const LineConfig* line = SimLine(config, key);
  if (!line) return NotSimLine(key);
  chip.DriveInput(line->offset, asserted != line->active_low, t);
  return Status::Ok();
}

}  // namespace er::hal::sim
