#pragma once
// Registration of scan pairs with no pose prior: FPFH features on thinned clouds, matched by
// RANSAC (Open3D, seeded), the result refined by point-to-plane ICP and scored by its overlap.
// It places scans without a tagged table angle and checks the tagged ones (register_scans.h).
#include <utility>
#include <vector>

#include "common/geometry.h"
#include "common/status.h"
#include "host/reconstruct/scan_cloud.h"

namespace er {

struct GlobalRegistrationOptions {
  // Voxel size the clouds are thinned to before features are computed (metres).
  double voxel = 0.003;
  // FPFH neighbourhood: radius (metres) and neighbour cap. About five voxels describes a patch
  // of a 15 cm object well enough to match across 45-degree views.
  double feature_radius = 0.015;
  int feature_max_neighbours = 100;
  // RANSAC inlier distance (metres) and the edge-length similarity a sample must pass.
  double ransac_distance = 0.0045;
  double edge_length_similarity = 0.9;
  // Keep only feature matches that are each other's nearest (fewer, cleaner correspondences).
  bool mutual_filter = true;
  // RANSAC iteration cap and the confidence at which it stops early.
  int max_iterations = 200000;
  double confidence = 0.9999;
  // Seed of Open3D's random generator, set before every pair: the same scans give the same
  // result on every run (with one OpenMP thread, as the deterministic mode runs).
  int seed = 1;
  // The RANSAC result is refined by point-to-plane ICP: first at `voxel` with this
  // correspondence distance, then at `refine_voxel` with `refine_distance` (metres).
  double coarse_refine_distance = 0.006;
  double refine_voxel = 0.0015;
  double refine_distance = 0.002;
  int refine_iterations = 40;
  // A result is confident when at least this fraction of the smaller scan's refined points
  // find a match within refine_distance, at a point-to-plane RMS of at most max_rms (metres).
  // The RMS is what tells right from wrong: a wrong fit (a scan folded onto a side of similar
  // shape) can overlap as much as a right fit of scans far apart, but lies several times
  // farther from the surface than the scanner's noise (docs/reconstruct.md).
  double min_overlap = 0.2;
  double max_rms = 0.0003;

  Status Check() const;
};

// One pair's result.
struct GlobalPair {
  int source = 0;  // scan indices
  int target = 0;
  Pose3 target_from_source = Pose3::Identity();
  double overlap = 0.0;  // of the smaller of the two (see min_overlap), after refinement
  double rms = 0.0;      // point-to-plane RMS of the matches (metres)
  bool confident = false;
};

// Registers each (source, target) pair of `pairs` (indices into scans). Features are computed
// once per scan. Throws er::Error on bad options or indices.
std::vector<GlobalPair> RegisterPairsGlobally(const std::vector<ScanCloud>& scans,
                                              const std::vector<std::pair<int, int>>& pairs,
                                              const GlobalRegistrationOptions& options);

}  // namespace er
