#include "host/reconstruct/truth_score.h"

#include <algorithm>
#include <random>

#include <Eigen/Geometry>

namespace er {
namespace {

double FaceArea(const TriMesh& m, std::size_t f) {
  const Eigen::Vector3d a = m.vertices[m.faces[f](0)].cast<double>();
  const Eigen::Vector3d b = m.vertices[m.faces[f](1)].cast<double>();
  const Eigen::Vector3d c = m.vertices[m.faces[f](2)].cast<double>();
  return 0.5 * (b - a).cross(c - a).norm();
}

// Uniform samples by area over the faces not skipped, about one per spacing^2 (at most
// max_samples; a fixed seed, so scores repeat).
std::vector<Eigen::Vector3f> SampleByArea(const TriMesh& m, const std::vector<bool>& skip,
                                          double spacing, std::size_t max_samples) {
  double total = 0.0;
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    if (!skip[f]) total += FaceArea(m, f);
  const double per_area = std::min(1.0 / (spacing * spacing), double(max_samples) / total);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(total * per_area) + m.faces.size());
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    if (skip[f]) continue;
    const double want = FaceArea(m, f) * per_area;
    const int k = static_cast<int>(want) + (u(rng) < want - std::floor(want) ? 1 : 0);
    const Eigen::Vector3f a = m.vertices[m.faces[f](0)];
    const Eigen::Vector3f b = m.vertices[m.faces[f](1)];
    const Eigen::Vector3f c = m.vertices[m.faces[f](2)];
    for (int i = 0; i < k; ++i) {
      float s = static_cast<float>(u(rng)), t = static_cast<float>(u(rng));
      if (s + t > 1.0f) {
        s = 1.0f - s;
        t = 1.0f - t;
      }
      out.push_back(a + s * (b - a) + t * (c - a));
    }
  }
  return out;
}

}  // namespace

Status TruthScoreOptions::Check() const {
  if (!(sample_spacing > 0.0)) return {Code::kInvalidArgument, "sample_spacing must be > 0"};
  if (max_samples < 100) return {Code::kInvalidArgument, "max_samples must be >= 100"};
  if (floor.allFinite() && std::abs(floor.head<3>().norm() - 1.0) > 1e-6)
    return {Code::kInvalidArgument, "floor needs a unit normal"};
  if (!(floor_band >= 0.0)) return {Code::kInvalidArgument, "floor_band must be >= 0"};
  if (!(near > 0.0)) return {Code::kInvalidArgument, "near must be > 0"};
  return Status::Ok();
}

// The reference's faces that are its floor face (see TruthScoreOptions::floor).
static std::vector<bool> FloorFaces(const TriMesh& truth, const TruthScoreOptions& o) {
  std::vector<bool> floor_face(truth.faces.size(), false);
  if (o.floor.allFinite()) {
    const Eigen::Vector3d up = o.floor.head<3>();
    for (std::size_t f = 0; f < truth.faces.size(); ++f) {
      const Eigen::Vector3d a = truth.vertices[truth.faces[f](0)].cast<double>();
      const Eigen::Vector3d b = truth.vertices[truth.faces[f](1)].cast<double>();
      const Eigen::Vector3d c = truth.vertices[truth.faces[f](2)].cast<double>();
      const Eigen::Vector3d n = (b - a).cross(c - a);
      bool low = true;
      for (const Eigen::Vector3d* p : {&a, &b, &c})
        low = low && up.dot(*p) + o.floor(3) <= o.floor_band;
      floor_face[f] = low && n.dot(up) < 0.0;
    }
  }
  return floor_face;
}

std::vector<Eigen::Vector3f> ReferenceSamples(const TriMesh& truth, const TruthScoreOptions& o) {
  ThrowIfError(o.Check());
  return SampleByArea(truth, FloorFaces(truth, o), o.sample_spacing, o.max_samples);
}

TruthScore ScoreAgainstTruth(const TriMesh& ours, const TriMesh& truth,
                             const TruthScoreOptions& o) {
  ThrowIfError(o.Check());
  if (ours.faces.empty() || truth.faces.empty())
    throw Error("scoring needs two triangle meshes");
  TruthScore s;
  Eigen::Vector3f lo = truth.vertices[0], hi = lo;
  for (const auto& v : truth.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  s.diagonal_m = (hi - lo).cast<double>().norm();
  s.near_m = o.near;

  const std::vector<bool> floor_face = FloorFaces(truth, o);
  s.floor_faces = static_cast<std::size_t>(std::count(floor_face.begin(), floor_face.end(), true));

  const std::vector<bool> none(ours.faces.size(), false);
  s.ours_to_truth = Summarise(PointToSurfaceDistances(
      truth, SampleByArea(ours, none, o.sample_spacing, o.max_samples)));
  const std::vector<double> back = PointToSurfaceDistances(
      ours, SampleByArea(truth, floor_face, o.sample_spacing, o.max_samples));
  std::size_t covered = 0;
  for (double d : back) covered += d <= o.near ? 1 : 0;
  s.truth_covered = back.empty() ? 0.0 : double(covered) / back.size();
  s.truth_to_ours = Summarise(back);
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
  j["near_m"] = s.near_m;
  j["truth_covered"] = s.truth_covered;
  j["floor_faces"] = s.floor_faces;
  return j;
}

}  // namespace er
