#pragma once
// rigd --preflight: opens every configured device, checks that the camera takes the configured
// format and size (and delivers a frame), and that the spool has room for a whole scan. One
// line per check, each naming the config field at fault.
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "common/clock.h"
#include "common/rig_config.h"
#include "common/status.h"
#include "firmware/spool.h"

namespace er {

struct PreflightOptions {
  std::string profile = "default";     // the scan whose spool space is checked
  double spool_margin = 1.25;          // the estimate of a scan's bytes is multiplied by this
  std::uint64_t spool_reserve_bytes = SpoolOptions{}.min_free_bytes;  // what the spool keeps free
  bool test_frame = true;              // also stream one frame from the camera

  Status Check() const;
};

struct PreflightCheck {
  std::string name;    // "camera format", "spool", "line step", ...
  bool ok = false;
  std::string detail;  // what was found, or what is wrong (naming the config field)
};

// Frames and an upper bound of their spooled bytes (wire header, tag and payload) for one scan.
struct ScanSize {
  std::uint64_t frames = 0;
  std::uint64_t bytes = 0;
};
ScanSize EstimateScanSize(const RigConfig& config, const ProfileConfig& profile);

// The spool check on its own: `free_bytes` available where the spool lives.
PreflightCheck CheckSpoolRoom(const RigConfig& config, const PreflightOptions& options,
                              std::uint64_t free_bytes, const std::string& where);

// Free bytes for an unprivileged writer at `dir`, or its nearest existing parent (statvfs).
Status FreeBytesAt(const std::string& dir, std::uint64_t& free_bytes, std::string& measured_at);

std::vector<PreflightCheck> RunPreflight(const RigConfig& config, const PreflightOptions& options,
                                         Clock& clock);

// Prints one line per check and returns the exit code: 0 when every check passed, else 1.
int PrintPreflight(const std::vector<PreflightCheck>& checks, std::ostream& out);

}  // namespace er
