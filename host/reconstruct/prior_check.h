#pragma once
// The tagged table angles checked against global pair results (global_registration.h): which
// pairs to register globally, which way the table turns, and which tagged angles to distrust.
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "host/reconstruct/global_registration.h"
#include "host/reconstruct/register_scans.h"

namespace er {

// The pairs to register globally: every pair with a scan whose angle is NaN (none tagged), and,
// when check_neighbours > 0, each tagged scan with its next check_neighbours tagged scans by
// angle (round the circle). Each unordered pair once, (later scan, earlier scan).
std::vector<std::pair<int, int>> GlobalPairsToRegister(const std::vector<double>& angles_deg,
                                                       int check_neighbours);

struct PriorCheckResult {
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // the axis the tagged angles turn about
  bool axis_decided = false;   // the confident results told the axis sign
  bool axis_reversed = false;  // ... and it is the opposite of the one given
  std::vector<PriorCheck> checks;
  // Per scan: its tagged angle is not trusted. Scans are dropped one at a time, the one with the
  // most contradictions beyond agreements first, until no contradiction is left among the rest.
  std::vector<bool> rejected;
};

// Compares each tagged pair's prior rotation (axis turned by angle_t - angle_s, the
// register_scans.h convention) with its global result under both axis signs. The sign under
// which more confident results agree wins; a tie keeps the given one. The checks are reported
// under the winning sign.
PriorCheckResult CheckPriors(const std::vector<double>& angles_deg,
                             const std::vector<GlobalPair>& global, const Eigen::Vector3d& axis,
                             double max_disagreement_deg);

}  // namespace er
