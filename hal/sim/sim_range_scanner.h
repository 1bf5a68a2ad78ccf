#pragma once
// The simulated range scanner: an organised range finder with one laser, the first line of
// $.range_scanner.lasers (it switches the others only for SetLaser). A Scan switches it on, ray-casts the scene from the
// scanner's true pose at the table's true angle, switches the laser off, and records the truth.
#include <map>
#include <memory>

#include "hal/digital_line.h"
#include "hal/range_scanner.h"
#include "hal/sim/sim_world.h"

namespace er::hal::sim {

class SimRangeScanner final : public RangeScanner {
 public:
  explicit SimRangeScanner(SimWorld& world);
  std::string Name() const override { return "sim-scanner"; }
  Status Scan(std::vector<RangeCapture>& out) override;
  std::vector<std::string> Lasers() const override { return {laser_line_}; }
  Status SetLaser(const std::string& line, bool on, Nanos& switched_ns) override;
  // ground_truth/scanner_truth.json:
  //   {"scans": [{"capture_ns", "table_angle_deg", "scanner_from_world", "intrinsics"}]}
  std::vector<Attachment> Attachments() override;

 private:
  SimWorld& world_;
  std::string laser_line_;
  std::unique_ptr<DigitalOutput> laser_;
  std::map<std::string, std::unique_ptr<DigitalOutput>> others_;  // the other lasers, by line
  std::uint64_t scans_ = 0;
  nlohmann::json truth_ = nlohmann::json::array();
};

}  // namespace er::hal::sim
