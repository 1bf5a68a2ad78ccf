#include "host/reconstruct/truth_score.h"

namespace er {

TruthScore ScoreAgainstTruth(const TriMesh& ours, const TriMesh& truth) {
  if (ours.faces.empty() || truth.faces.empty())
    throw Error("scoring needs two triangle meshes");
  TruthScore s;
  Eigen::Vector3f lo = truth.vertices[0], hi = lo;
  for (const auto& v : truth.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  s.diagonal_m = (hi - lo).cast<double>().norm();
  s.ours_to_truth = Summarise(PointToSurfaceDistances(truth, ours.vertices));
  s.truth_to_ours = Summarise(PointToSurfaceDistances(ours, truth.vertices));
  return s;
}

nlohmann::json TruthScoreJson(const TruthScore& s) {
  const double pct = s.diagonal_m > 0 ? 100.0 / s.diagonal_m : 0.0;
  auto stats = [&](const DistanceStats& d) {
    return nlohmann::json{{"mean_m", d.mean},  {"mean_pct", d.mean * pct},
                          {"p95_m", d.p95},    {"p95_pct", d.p95 * pct},
                          {"max_m", d.max},    {"points", d.count}};
  };
  nlohmann::json j = stats(s.ours_to_truth);
  j["diagonal_m"] = s.diagonal_m;
  j["truth_to_ours"] = stats(s.truth_to_ours);
  return j;
}

}  // namespace er
