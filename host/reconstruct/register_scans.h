#pragma once
// Registers turntable scans into one frame. Scans with a tagged table angle get a prior from it,
// refined by pairwise point-to-plane ICP from coarse to fine; scans without one, and those whose
// angle a confident global result contradicts, are placed by global registration (FPFH and
// RANSAC, global_registration.h) against the scans already placed. Then a pose-graph
// optimisation and a multi-view ICP over all placed scans. world = the first scan's frame.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/geometry.h"
#include "common/status.h"
#include "host/reconstruct/global_registration.h"
#include "host/reconstruct/multiview_icp.h"
#include "host/reconstruct/scan_cloud.h"

namespace er {

// One coarse-to-fine ICP level.
struct IcpLevel {
  double voxel = 0.002;           // voxel size the clouds are downsampled to (metres; 0 = none)
  double max_distance = 0.005;    // correspondence distance (metres)
  int iterations = 30;            // ICP iteration cap
};

struct RegistrationOptions {
  // The table's rotation axis in the scan frame (direction of table +z, common/geometry.h:
  // world_from_scan_i turns by angle_0 - angle_i about it). Stanford's bunny turns about -y.
  Eigen::Vector3d axis{0.0, -1.0, 0.0};
  // Also try the opposite axis sign for the first neighbour's prior and keep the better overlap
  // (for data whose axis sign is only a guess; the reported axis is measured from the poses).
  bool try_axis_flip = true;
  // Known point on the axis in the scan frame. Unset (NaN) = unknown: each new scan is tried
  // with its centroid on its predecessor's and about centres estimated from the scans placed so
  // far; each is registered against all scans placed so far, the best overlap wins.
  Eigen::Vector3d axis_point{NAN, NAN, NAN};
  // Offsets (degrees) tried around each nominal relative angle at the first level; the one with
  // the best overlap wins. Nominal angles may be off by several degrees.
  std::vector<double> angle_offsets_deg{0, -4, 4, -8, 8, -12, 12, -16, 16};
  // A coarse ICP result that turns its candidate prior by more than this (degrees) has slid
  // off into another fit: with small overlap (60 deg spacing) a scan can match the placed
  // scans better folded onto a side already seen than where it belongs. Such results are
  // dropped; when all are, the sweep is repeated with the second level's correspondence
  // distance, and failing that the best unrefined prior is kept for the finer levels.
  double max_coarse_turn_deg = 10.0;
  // A tagged scan farther than this (degrees) from every placed tagged scan waits until the
  // scans between are placed (globally, or by their own angles): against far-off scans alone its
  // coarse sweep has little overlap to work with and can settle on a wrong fit.
  double max_prior_gap_deg = 100.0;
  // Coarse-to-fine levels; the first one is the one the offsets are tried at.
  std::vector<IcpLevel> levels{{0.005, 0.02, 40}, {0.002, 0.006, 40}, {0.001, 0.003, 50}};
  // Pairs other than neighbours whose overlap (fraction of matched points at the last level)
  // reaches this join the pose graph as loop closures.
  double min_loop_overlap = 0.15;
  // Add the edge from the last scan (by angle) back to the first when the scans go round.
  bool close_loop = true;
  // Pose-graph optimisation (Open3D GlobalOptimization, Levenberg-Marquardt).
  bool global_optimisation = true;
  // Final simultaneous multi-view ICP after the pose graph (iterations = 0: off).
  MultiViewOptions multiview;
  // Registration without a prior: every pair with a scan that has no tagged angle, and, when
  // check_priors, each tagged scan with its check_neighbours next ones by angle.
  GlobalRegistrationOptions global;
  // Check the tagged angles against confident global results: a prior that one contradicts is
  // reported and the scan placed globally; when the results fit the angles only about the
  // opposite axis, the axis is reversed (and reported).
  bool check_priors = true;
  int check_neighbours = 1;
  // A prior contradicts a confident global result when their rotations differ by more than
  // this (degrees): far beyond the angle offsets the prior is swept over.
  double max_prior_disagreement_deg = 20.0;

  Status Check() const;
};

// How a scan came to its pose.
enum class ScanPlacement {
  kReference,     // scan 0: the world frame
  kTaggedPrior,   // from its table angle, refined by ICP against the scans placed before it
  kGlobal,        // from a global pair result, refined by ICP against the scans placed before it
  kUnregistered,  // no confident global result joins it to the placed scans: left out
};
const char* ScanPlacementName(ScanPlacement placement);

struct ScanRegistration {
  bool tagged = false;         // it came with a table angle
  bool prior_rejected = false; // ... which a confident global result contradicted
  ScanPlacement placement = ScanPlacement::kUnregistered;
  int placed_against = -1;     // kGlobal: the scan whose pair result placed it
  // The overlap that carried it: the fraction of its coarse points within the coarse
  // correspondence distance of the scans placed before it, at its refined pose (kGlobal: also
  // the pair result's overlap, see GlobalPair).
  double placement_overlap = 0.0;
  double global_overlap = 0.0;
  // Under the final poses (after the pose graph and multi-view ICP): the fraction of its
  // thinned points within the multi-view distance of another placed scan, and their
  // point-to-plane RMS (metres).
  double overlap = 0.0;
  double rms = 0.0;
};

// A tagged pair checked against its global result.
struct PriorCheck {
  int source = 0;
  int target = 0;
  double disagreement_deg = 0.0;  // rotation between the prior and the global result
  double global_overlap = 0.0;
  double global_rms = 0.0;
  bool confident = false;  // the global result was confident (else it checked nothing)
  bool contradicts = false;
};

// Residuals of one scan pair under the final poses.
struct PairResidual {
  int source = 0;           // scan indices (input order)
  int target = 0;
  bool neighbours = false;  // a neighbour (odometry) edge, else a loop closure
  double overlap = 0.0;     // fraction of the source's points with a match within max_distance
  double rms = 0.0;         // RMS point-to-plane distance of those matches (metres)
};

struct RegistrationResult {
  std::vector<Pose3> world_from_scan;  // input order; [0] is identity
  std::vector<PairResidual> pairs;
  // The table axis estimated from the final poses (world frame, direction of table +z).
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  // Per scan: its measured turn about that axis (degrees, = angle_0 - angle_i when nominal).
  std::vector<double> turn_deg;
  std::vector<double> offsets_deg;                 // per scan: offset chosen against its predecessor
  std::vector<ScanRegistration> scans;             // per scan, input order
  std::vector<PriorCheck> prior_checks;
  // The tagged angles fitted the global results only about the opposite of the given axis.
  bool axis_reversed = false;
  MultiViewReport multiview;
  double seconds = 0.0;
};

// scans and angles_deg (table angle of each scan; NaN = none tagged) are parallel. Scans left
// unregistered keep the identity pose and stay out of the pairs. Throws er::Error on bad input,
// when scan 0 (the world) joins no other scan, and when the final poses contradict a confident
// global result (ambiguous: two confident fits of the same scans).
RegistrationResult RegisterScans(const std::vector<ScanCloud>& scans,
                                 const std::vector<double>& angles_deg,
                                 const RegistrationOptions& options);

// Residuals of every ordered scan pair that overlaps (overlap >= min_overlap) under the given
// poses: the source thinned to `voxel` (0 = every point) against the target's full resolution,
// point-to-plane, matches within max_distance. For reports and for
// comparing pose sets (ours against a lab's).
std::vector<PairResidual> EvaluatePairs(const std::vector<ScanCloud>& scans,
                                        const std::vector<Pose3>& world_from_scan, double voxel,
                                        double max_distance, double min_overlap = 0.05);

// Rotation angle (degrees) of a relative pose, and its translation length.
double RotationAngleDeg(const Pose3& pose);

}  // namespace er
