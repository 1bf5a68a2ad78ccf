#include "hal/sim/sim_range_scanner.h"

namespace er::hal::sim {
namespace {

// A line laser sweeps the object in about this long.
constexpr Nanos kScanTimeNs = 200 * kNsPerMs;

// The scanner's calibrated grid for the configured rows x cols.
Intrinsics ScanGrid(const RigConfig& config) {
  return config.calibration.scanner.Scaled(config.range_scanner.cols, config.range_scanner.rows);
}

}  // namespace

SimRangeScanner::SimRangeScanner(SimWorld& world) : world_(world) {
  const std::vector<std::string>& lasers = world_.config.range_scanner.lasers;
  if (!lasers.empty()) laser_line_ = lasers.front();
  // A missing laser line leaves laser_ null; Scan reports it.
  (void)world_.OpenOutput(laser_line_, laser_);
  for (std::size_t i = 1; i < lasers.size(); ++i)
    (void)world_.OpenOutput(lasers[i], others_[lasers[i]]);
}

Status SimRangeScanner::SetLaser(const std::string& line, bool on, Nanos& switched_ns) {
  DigitalOutput* out = line == laser_line_ ? laser_.get() : nullptr;
  auto it = others_.find(line);
  if (it != others_.end()) out = it->second.get();
  if (!out) return {Code::kNotFound, "sim-scanner: no laser on sim line " + line};
  ER_RETURN_IF_ERROR(out->Set(on));
  switched_ns = world_.clock.Now();
  return Status::Ok();
}

Status SimRangeScanner::Scan(std::vector<RangeCapture>& captures) {
  if (!laser_)
    return {Code::kNotFound, "sim-scanner: laser line '" + laser_line_ + "' is not a sim line"};
  captures.assign(1, RangeCapture{});
  RangeCapture& out = captures.front();
  out.laser = laser_line_;
  if (!world_.scene)
    return world_.scene_status.ok() ? Status(Code::kFault, "sim-scanner: no scene")
                                    : world_.scene_status.Prefixed("sim-scanner");
  ER_RETURN_IF_ERROR(laser_->Set(true));
  Clock& clock = world_.clock;
  const RigConfig& config = world_.config;
  const Nanos t = clock.Now();
  const double angle = world_.table.TrueAngleAt(t);
  const Pose3 scanner_from_table =
      config.sim.true_scanner_from_table.value_or(config.calibration.scanner_from_table);
  const Pose3 scanner_from_world = scanner_from_table * TableFromWorld(angle);
  const Intrinsics grid = ScanGrid(config);
  out.scan = world_.scene->ScanRange(scanner_from_world, grid, config.sim.range_noise_m,
                                     config.sim.seed * 7919u + scans_ + 1);
  out.capture_ns = t;
  out.exposure_us = static_cast<double>(kScanTimeNs) / 1e3;
  clock.SleepUntil(t + kScanTimeNs);
  const Status off = laser_->Set(false);
  truth_.push_back({{"scan", scans_},
                    {"capture_ns", t},
                    {"table_angle_deg", angle},
                    {"scanner_from_world", PoseToJson(scanner_from_world)},
                    {"intrinsics", IntrinsicsToJson(grid)}});
  ++scans_;
  return off;
}

std::vector<Attachment> SimRangeScanner::Attachments() {
  const std::string json = nlohmann::json{{"scans", truth_}}.dump(1);
  return {{"ground_truth/scanner_truth.json", std::vector<std::uint8_t>(json.begin(), json.end())}};
}

}  // namespace er::hal::sim
