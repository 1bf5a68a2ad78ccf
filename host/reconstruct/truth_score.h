#pragma once
// A reconstruction against a reference surface (a simulated capture's ground_truth/mesh.ply, a
// lab's model), both in the same frame: distances both ways, also as a percentage of the
// reference's bounding-box diagonal (the object's size).
#include <nlohmann/json.hpp>

#include "common/mesh.h"
#include "host/reconstruct/mesh_distance.h"

namespace er {

struct TruthScore {
  double diagonal_m = 0.0;        // the reference's bounding-box diagonal
  DistanceStats ours_to_truth;    // our vertices to the reference surface
  DistanceStats truth_to_ours;    // the reference's vertices to our surface (also unseen parts)
};

TruthScore ScoreAgainstTruth(const TriMesh& ours, const TriMesh& truth);
// {"diagonal_m", "mean_m", "mean_pct", "p95_m", "p95_pct", "max_m", "truth_to_ours": {...}}:
// the top-level figures are ours -> truth.
nlohmann::json TruthScoreJson(const TruthScore& score);

}  // namespace er
