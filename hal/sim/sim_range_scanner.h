#pragma once
// The simulated range scanner: switches its laser line on, ray-casts the scene from the
// scanner's true pose at the table's true angle, switches the laser off, and records the truth.
#include <memory>

#include "hal/digital_line.h"
#include "hal/range_scanner.h"
#include "hal/sim/sim_world.h"

namespace er::hal::sim {

class SimRangeScanner final : public RangeScanner {
 public:
  explicit SimRangeScanner(SimWorld& world);
  std::string Name() const override { return "sim-scanner"; }
  Status Scan(RangeCapture& out) override;
  // ground_truth/scanner_truth.json:
  //   {"scans": [{"capture_ns", "table_angle_deg", "scanner_from_world", "intrinsics"}]}
  std::vector<Attachment> Attachments() override;

 private:
  SimWorld& world_;
  std::unique_ptr<DigitalOutput> laser_;
  std::uint64_t scans_ = 0;
  nlohmann::json truth_ = nlohmann::json::array();
};

}  // namespace er::hal::sim
