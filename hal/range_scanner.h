#pragma once
// A range scanner: the simulated one, or a line laser with the colour camera (issue: firmware).
#include "common/clock.h"
#include "common/range_scan.h"
#include "common/status.h"
#include "hal/device.h"

namespace er::hal {

struct RangeCapture {
  RangeScan scan;             // in the scanner's frame
  Nanos capture_ns = 0;       // start of the scan
  double exposure_us = 0;
};

class RangeScanner : public Device {
 public:
  // One organised range image of whatever is on the table now. The scanner switches its own
  // laser; it leaves it off when it returns.
  virtual Status Scan(RangeCapture& out) = 0;
};

}  // namespace er::hal
