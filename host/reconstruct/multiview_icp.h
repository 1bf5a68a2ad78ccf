#pragma once
// Simultaneous point-to-plane ICP over all scans at once: every iteration matches each scan's
// points against every other scan and solves one linear system for all poses (the first scan
// stays fixed). Pairwise ICP plus a pose graph leaves weakly overlapping scans off by a fraction
// of a degree; solving jointly spreads every overlap's constraint over all poses.
// Written here because Open3D 0.16 offers only pairwise ICP and the pose graph.
#include <vector>

#include "common/geometry.h"
#include "common/status.h"
#include "host/reconstruct/scan_cloud.h"

namespace er {

struct MultiViewOptions {
  // Voxel size the query points of each scan are thinned to (metres; 0 = every point). Matches
  // are always sought among the other scans' full-resolution points.
  double voxel = 0.001;
  // Correspondence distance (metres).
  double max_distance = 0.0015;
  // Normals of a match must agree within this angle (degrees).
  double max_normal_deg = 45.0;
  // Iteration cap; stops earlier when no pose moves by more than `tolerance` (radians / metres).
  int iterations = 30;
  double tolerance = 1e-5;
  // Worker threads for the matching (0 = hardware concurrency).
  int threads = 0;

  Status Check() const;
};

struct MultiViewReport {
  int iterations = 0;
  double rms = 0.0;            // point-to-plane RMS of the last iteration's matches (metres)
  std::size_t matches = 0;     // in the last iteration
};

// Refines world_from_scan in place (world_from_scan[0] is held fixed). Throws er::Error on bad
// options or sizes.
MultiViewReport RefineMultiView(const std::vector<ScanCloud>& scans,
                                std::vector<Pose3>& world_from_scan,
                                const MultiViewOptions& options);

}  // namespace er
