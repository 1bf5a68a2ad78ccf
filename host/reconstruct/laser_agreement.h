#pragma once
// How well a line-laser rig's lasers agree: where two lasers light the same surface, the
// distance of each one's points to the other's, with no registration between them. A rig whose
// calibration is off (a laser plane or cam_from_table) puts each laser's copy of the object in
// a different place; this is the figure that shows it, on any capture, with no truth at hand.
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/status.h"
#include "host/reconstruct/laser_profile.h"

namespace er {

struct LaserAgreementOptions {
  // The other laser's points within this distance of a point make its local surface (metres).
  // About two stops apart 8 cm from the axis at 0.9 degrees: both lasers' profiles interleave.
  double radius = 0.003;
  // A point counts only where the other laser has at least this many points around it, and they
  // span a surface rather than one stripe (their plane fit's second extent at least
  // min_spread, metres).
  int min_neighbours = 8;
  double min_spread = 0.0005;
  // Points at or below this height above the table top are the table (metres).
  double table_margin = 0.0005;

  Status Check() const;
};

struct LaserPairAgreement {
  int laser_a = 0, laser_b = 1;  // the profiles' laser indices
  std::size_t points = 0;        // points of either laser with the other's surface around them
  double median = 0.0, p95 = 0.0;  // point-to-local-plane distance, metres
};

// Every pair of lasers in profiles, both ways (a's points to b's surface and b's to a's).
// A pair with no shared surface has points == 0.
std::vector<LaserPairAgreement> MeasureLaserAgreement(const std::vector<LaserProfile>& profiles,
                                                      const Pose3& cam_from_table,
                                                      const LaserAgreementOptions& options = {});

}  // namespace er
