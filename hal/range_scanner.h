#pragma once
// A range scanner: the simulated one, or line lasers with the colour camera.
#include <string>
#include <vector>

#include "common/clock.h"
#include "common/range_scan.h"
#include "common/status.h"
#include "hal/device.h"

namespace er::hal {

// One range frame: an organised range image, or one line laser's profile (common/range_scan.h).
struct RangeCapture {
  RangeScan scan;             // in the scanner's frame
  std::string laser;          // the line of the laser that lit it ($.range_scanner.lasers)
  Nanos capture_ns = 0;       // start of the scan (the laser-on frame's exposure for a profile)
  double exposure_us = 0;
};

class RangeScanner : public Device {
 public:
  // The range frames of whatever is on the table now, one per laser the scanner switches, in
  // the order of $.range_scanner.lasers. The scanner switches its own lasers and leaves them off
  // when it returns.
  virtual Status Scan(std::vector<RangeCapture>& out) = 0;
  // The lasers of the frames each Scan returns, in order.
  virtual std::vector<std::string> Lasers() const = 0;
  // Switches one laser of $.range_scanner.lasers by its line, for frames the camera takes with
  // it on (calibration); `switched_ns` is when it switched.
  virtual Status SetLaser(const std::string& line, bool on, Nanos& switched_ns) = 0;
};

}  // namespace er::hal
