#include "host/reconstruct/prior_check.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include <Eigen/Geometry>

namespace er {
namespace {

constexpr double kDeg = M_PI / 180.0;

bool Tagged(double a) { return std::isfinite(a); }

// Rotation (degrees) between the prior t_from_s (axis turned by a_t - a_s) and the global one.
double Disagreement(const Eigen::Vector3d& axis, double a_s, double a_t, const Pose3& global) {
  const Eigen::Matrix3d prior = Eigen::AngleAxisd((a_t - a_s) * kDeg, axis).toRotationMatrix();
  return Eigen::AngleAxisd(prior.transpose() * global.linear()).angle() / kDeg;
}

}  // namespace

std::vector<std::pair<int, int>> GlobalPairsToRegister(const std::vector<double>& angles_deg,
                                                       int check_neighbours) {
  const int n = static_cast<int>(angles_deg.size());
  std::set<std::pair<int, int>> pairs;
  auto add = [&](int a, int b) {
    if (a != b) pairs.insert({std::max(a, b), std::min(a, b)});
  };
  std::vector<int> tagged;
  for (int i = 0; i < n; ++i) {
    if (Tagged(angles_deg[i])) {
      tagged.push_back(i);
    } else {
      for (int j = 0; j < n; ++j) add(i, j);
    }
  }
  auto wrapped = [&](int i) {
    const double a = std::fmod(angles_deg[i], 360.0);
    return a < 0 ? a + 360.0 : a;
  };
  std::stable_sort(tagged.begin(), tagged.end(),
                   [&](int a, int b) { return wrapped(a) < wrapped(b); });
  const int m = static_cast<int>(tagged.size());
  for (int k = 0; k < m; ++k)
    for (int d = 1; d <= check_neighbours && d < m; ++d) add(tagged[k], tagged[(k + d) % m]);
  return {pairs.begin(), pairs.end()};
}

PriorCheckResult CheckPriors(const std::vector<double>& angles_deg,
                             const std::vector<GlobalPair>& global, const Eigen::Vector3d& axis,
                             double max_disagreement_deg) {
  const int n = static_cast<int>(angles_deg.size());
  const Eigen::Vector3d given = axis.normalized();
  PriorCheckResult out;
  int agree_given = 0, agree_reversed = 0;
  for (const GlobalPair& g : global) {
    const double as = angles_deg[g.source], at = angles_deg[g.target];
    if (!g.confident || !Tagged(as) || !Tagged(at)) continue;
    agree_given += Disagreement(given, as, at, g.target_from_source) <= max_disagreement_deg;
    agree_reversed += Disagreement(-given, as, at, g.target_from_source) <= max_disagreement_deg;
  }
  out.axis_decided = agree_given != agree_reversed;
  out.axis_reversed = agree_reversed > agree_given;
  out.axis = out.axis_reversed ? Eigen::Vector3d(-given) : given;

  for (const GlobalPair& g : global) {
    const double as = angles_deg[g.source], at = angles_deg[g.target];
    if (!Tagged(as) || !Tagged(at)) continue;
    PriorCheck c;
    c.source = g.source;
    c.target = g.target;
    c.disagreement_deg = Disagreement(out.axis, as, at, g.target_from_source);
    c.global_overlap = g.overlap;
    c.global_rms = g.rms;
    c.confident = g.confident;
    c.contradicts = g.confident && c.disagreement_deg > max_disagreement_deg;
    out.checks.push_back(c);
  }
  // One wrong angle contradicts both its neighbours, each of which the others agree with: drop
  // the scan with the most contradictions beyond its agreements (the later one on a tie; scan 0
  // is the world either way), until no contradiction is left among the rest.
  out.rejected.assign(n, false);
  for (;;) {
    std::vector<int> net(n, 0), contra(n, 0);
    for (const PriorCheck& c : out.checks) {
      if (!c.confident || out.rejected[c.source] || out.rejected[c.target]) continue;
      const int d = c.contradicts ? 1 : -1;
      net[c.source] += d;
      net[c.target] += d;
      contra[c.source] += c.contradicts;
      contra[c.target] += c.contradicts;
    }
    int worst = -1;
    for (int i = 0; i < n; ++i)
      if (contra[i] > 0 && (worst < 0 || net[i] >= net[worst])) worst = i;
    if (worst < 0) break;
    out.rejected[worst] = true;
  }
  return out;
}

}  // namespace er
