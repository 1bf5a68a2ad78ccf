#pragma once
// A reconstruction against a reference surface (a simulated capture's ground_truth/mesh.ply, a
// lab's model), both in the same frame. Both surfaces are sampled by area (so a dense patch of
// vertices does not weigh more than a sparse one) and scored both ways: ours to the reference
// (how far our surface strays) and the reference to ours (what we missed: a hole cannot hide),
// plus the share of the reference within `near` of ours. Distances are also given as a
// percentage of the reference's bounding-box diagonal (the object's size).
#include <cmath>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/mesh.h"
#include "common/status.h"
#include "host/reconstruct/mesh_distance.h"

namespace er {

struct TruthScoreOptions {
  // About one sample per sample_spacing^2 of area on each surface (metres); raised on large
  // surfaces so that neither side takes more than max_samples.
  double sample_spacing = 0.0005;
  std::size_t max_samples = 1000000;
  // The plane the object stands on, height(x) = floor.head<3>().dot(x) + floor(3) with a unit
  // normal pointing up; NaN = none. No scanner sees the face the object stands on, so the
  // reference's faces within floor_band of the plane and facing down are left out of
  // reference -> ours (ours -> reference still measures against the whole reference).
  Eigen::Vector4d floor{NAN, NAN, NAN, NAN};
  double floor_band = 0.001;
  // Coverage: a reference sample closer than this to our surface counts as covered (metres).
  double near = 0.0005;

  Status Check() const;
};

struct TruthScore {
  double diagonal_m = 0.0;        // the reference's bounding-box diagonal
  DistanceStats ours_to_truth;    // samples of our surface to the reference surface
  DistanceStats truth_to_ours;    // samples of the reference (without its floor face) to ours
  double near_m = 0.0;            // the options' near
  double truth_covered = 0.0;     // share of the reference samples within near_m of ours
  std::size_t floor_faces = 0;    // reference faces left out as the floor face
};

// Throws er::Error on bad options or a mesh without faces.
TruthScore ScoreAgainstTruth(const TriMesh& ours, const TriMesh& truth,
                             const TruthScoreOptions& options = {});
// The reference samples the reference -> ours figures are measured on: by area, the floor face
// left out (a fixed seed: the same samples every call).
std::vector<Eigen::Vector3f> ReferenceSamples(const TriMesh& truth,
                                              const TruthScoreOptions& options = {});
// {"diagonal_m", "mean_m", "mean_pct", "p95_m", "p95_pct", "max_m", "points", "truth_to_ours":
// {...}, "near_m", "truth_covered", "floor_faces"}: the top-level figures are ours -> truth.
nlohmann::json TruthScoreJson(const TruthScore& score);

}  // namespace er
