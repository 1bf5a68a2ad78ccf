// Turntable registration on Open3D: point-to-plane ICP per neighbour pair (coarse to fine, with
// a small sweep of angle offsets at the coarse level) and GlobalOptimization over the pose graph.
#include "host/reconstruct/register_scans.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/pipelines/registration/GlobalOptimization.h>
#include <open3d/pipelines/registration/PoseGraph.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>

#include "common/log.h"
#include "host/reconstruct/o3d_util.h"
#include "host/reconstruct/prior_check.h"

namespace er {
namespace {

namespace reg = open3d::pipelines::registration;
using Cloud = open3d::geometry::PointCloud;
using CloudPtr = std::shared_ptr<Cloud>;

constexpr double kDeg = M_PI / 180.0;

// One scan at every level.
struct Pyramid {
  std::vector<CloudPtr> level;
  Eigen::Vector3d centroid;
};

Eigen::Matrix4d Rotation(const Eigen::Vector3d& axis, double deg, const Eigen::Vector3d& from,
                         const Eigen::Vector3d& to) {
  // x -> R (x - from) + to
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(deg * kDeg, axis).toRotationMatrix();
  m.block<3, 3>(0, 0) = r;
  m.block<3, 1>(0, 3) = to - r * from;
  return m;
}

reg::RegistrationResult Icp(const Cloud& src, const Cloud& tgt, const IcpLevel& l,
                            const Eigen::Matrix4d& init) {
  return reg::RegistrationICP(src, tgt, l.max_distance, init,
                              reg::TransformationEstimationPointToPlane(),
                              reg::ICPConvergenceCriteria(1e-7, 1e-7, l.iterations));
}

double Overlap(const Cloud& src, const Cloud& tgt, double dist, const Eigen::Matrix4d& t) {
  return reg::EvaluateRegistration(src, tgt, dist, t).fitness_;
}

}  // namespace

Status RegistrationOptions::Check() const {
  if (!(axis.norm() > 0.0)) return {Code::kInvalidArgument, "axis must be non-zero"};
  if (levels.empty()) return {Code::kInvalidArgument, "levels must not be empty"};
  for (const auto& l : levels) {
    if (l.voxel < 0.0 || !(l.max_distance > 0.0) || l.iterations < 1)
      return {Code::kInvalidArgument, "each ICP level needs voxel >= 0, max_distance > 0, "
                                      "iterations >= 1"};
  }
  if (angle_offsets_deg.empty())
    return {Code::kInvalidArgument, "angle_offsets_deg must hold at least 0"};
  if (!(max_coarse_turn_deg > 0.0))
    return {Code::kInvalidArgument, "max_coarse_turn_deg must be > 0"};
  if (min_loop_overlap < 0.0 || min_loop_overlap > 1.0)
    return {Code::kInvalidArgument, "min_loop_overlap must be in [0, 1]"};
  ER_RETURN_IF_ERROR(multiview.Check().Prefixed("multiview"));
  ER_RETURN_IF_ERROR(global.Check().Prefixed("global"));
  if (check_neighbours < 0) return {Code::kInvalidArgument, "check_neighbours must be >= 0"};
  if (!(max_prior_gap_deg > 0.0)) return {Code::kInvalidArgument, "max_prior_gap_deg must be > 0"};
  if (!(max_prior_disagreement_deg > 0.0))
    return {Code::kInvalidArgument, "max_prior_disagreement_deg must be > 0"};
  return Status::Ok();
}

const char* ScanPlacementName(ScanPlacement p) {
  switch (p) {
    case ScanPlacement::kReference: return "reference";
    case ScanPlacement::kTaggedPrior: return "tagged_prior";
    case ScanPlacement::kGlobal: return "global";
    case ScanPlacement::kUnregistered: return "unregistered";
  }
  return "?";
}

double RotationAngleDeg(const Pose3& pose) {
  return Eigen::AngleAxisd(pose.rotation()).angle() / kDeg;
}

namespace {

// Point-to-plane residual of source's (thinned) points against target's full-resolution points.
PairResidual Residual(const Cloud& source, const Cloud& target,
                      const open3d::geometry::KDTreeFlann& tree, const Eigen::Matrix4d& t_from_s,
                      double max_distance) {
  PairResidual r;
  std::vector<int> idx(1);
  std::vector<double> d2(1);
  double sq = 0.0;
  std::size_t matched = 0;
  const Eigen::Matrix3d rot = t_from_s.block<3, 3>(0, 0);
  const Eigen::Vector3d tr = t_from_s.block<3, 1>(0, 3);
  for (const auto& p : source.points_) {
    const Eigen::Vector3d q = rot * p + tr;
    if (tree.SearchKNN(q, 1, idx, d2) < 1 || d2[0] > max_distance * max_distance) continue;
    const double e = target.normals_[idx[0]].dot(q - target.points_[idx[0]]);
    sq += e * e;
    ++matched;
  }
  r.overlap = source.points_.empty() ? 0.0 : double(matched) / source.points_.size();
  r.rms = matched ? std::sqrt(sq / matched) : 0.0;
  return r;
}

// One scan's points against the union of others (each moved into its target's frame by
// t_from_i): the nearest match among them within max_distance, point-to-plane.
struct ScanResidual {
  double overlap = 0.0;
  double rms = 0.0;
};

ScanResidual ResidualAgainstAll(const Cloud& source, const std::vector<CloudPtr>& full,
                                const std::vector<std::unique_ptr<open3d::geometry::KDTreeFlann>>& tree,
                                const std::vector<int>& others,
                                const std::vector<Eigen::Matrix4d>& t_from_i, double max_distance) {
  ScanResidual r;
  std::vector<int> idx(1);
  std::vector<double> d2(1);
  double sq = 0.0;
  std::size_t matched = 0;
  for (const auto& p : source.points_) {
    double best = max_distance * max_distance;
    double e_best = 0.0;
    bool found = false;
    for (std::size_t k = 0; k < others.size(); ++k) {
      const int j = others[k];
      const Eigen::Vector3d q = (t_from_i[k] * p.homogeneous()).head<3>();
      if (tree[j]->SearchKNN(q, 1, idx, d2) < 1 || d2[0] > best) continue;
      best = d2[0];
      e_best = full[j]->normals_[idx[0]].dot(q - full[j]->points_[idx[0]]);
      found = true;
    }
    if (!found) continue;
    sq += e_best * e_best;
    ++matched;
  }
  r.overlap = source.points_.empty() ? 0.0 : double(matched) / source.points_.size();
  r.rms = matched ? std::sqrt(sq / matched) : 0.0;
  return r;
}

}  // namespace

std::vector<PairResidual> EvaluatePairs(const std::vector<ScanCloud>& scans,
                                        const std::vector<Pose3>& world_from_scan, double voxel,
                                        double max_distance, double min_overlap) {
  if (scans.size() != world_from_scan.size()) throw Error("one pose per scan is needed");
  const int n = static_cast<int>(scans.size());
  std::vector<CloudPtr> full(n), thin(n);
  std::vector<std::unique_ptr<open3d::geometry::KDTreeFlann>> tree(n);
  for (int i = 0; i < n; ++i) {
    full[i] = o3d::ToPointCloud(scans[i]);
    thin[i] = o3d::Downsample(*full[i], voxel);
    tree[i] = std::make_unique<open3d::geometry::KDTreeFlann>(*full[i]);
  }
  std::vector<PairResidual> out;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      const Eigen::Matrix4d t_from_s = (world_from_scan[j].inverse() * world_from_scan[i]).matrix();
      PairResidual r = Residual(*thin[i], *full[j], *tree[j], t_from_s, max_distance);
      if (r.overlap < min_overlap) continue;
      r.source = i;
      r.target = j;
      out.push_back(r);
    }
  return out;
}

RegistrationResult RegisterScans(const std::vector<ScanCloud>& scans,
                                 const std::vector<double>& angles_deg,
                                 const RegistrationOptions& o) {
  ThrowIfError(o.Check());
  const int n = static_cast<int>(scans.size());
  if (n < 2) throw Error("registration needs at least two scans");
  if (angles_deg.size() != scans.size()) throw Error("one table angle per scan is needed");
  const auto t0 = std::chrono::steady_clock::now();
  auto log = Log("reconstruct");
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Warning);

  std::vector<Pyramid> pyr(n);
  for (int i = 0; i < n; ++i) {
    if (scans[i].points.empty()) throw Error("scan " + std::to_string(i) + " has no points");
    auto full = o3d::ToPointCloud(scans[i]);
    for (const auto& l : o.levels) pyr[i].level.push_back(o3d::Downsample(*full, l.voxel));
    pyr[i].centroid = scans[i].Centroid();
  }
  const int last = static_cast<int>(o.levels.size()) - 1;
  const IcpLevel& fine = o.levels[last];
  const IcpLevel& l0 = o.levels[0];
  const double eval_dist = std::max(l0.voxel, 0.25 * l0.max_distance);
  const bool known_centre = o.axis_point.allFinite();

  RegistrationResult out;
  out.offsets_deg.assign(n, 0.0);
  out.scans.assign(n, ScanRegistration{});
  std::vector<bool> tagged(n);
  for (int i = 0; i < n; ++i) out.scans[i].tagged = tagged[i] = std::isfinite(angles_deg[i]);

  // Global pair results: for the scans without an angle, and as a check of the tagged ones.
  std::vector<GlobalPair> global;
  const auto global_pairs = GlobalPairsToRegister(angles_deg, o.check_priors ? o.check_neighbours : 0);
  if (!global_pairs.empty()) {
    const auto tg = std::chrono::steady_clock::now();
    global = RegisterPairsGlobally(scans, global_pairs, o.global);
    const auto confident = std::count_if(global.begin(), global.end(),
                                         [](const GlobalPair& g) { return g.confident; });
    log->info("global registration: {} pairs, {} confident, {:.2f} s", global.size(), confident,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - tg).count());
  }
  Eigen::Vector3d axis = o.axis.normalized();
  bool axis_sign_known = !o.try_axis_flip;
  std::vector<bool> rejected(n, false);
  if (o.check_priors) {
    const PriorCheckResult pc = CheckPriors(angles_deg, global, axis, o.max_prior_disagreement_deg);
    if (pc.axis_decided) {
      if (pc.axis_reversed && !o.try_axis_flip) {
        out.axis_reversed = true;
        log->warn("the tagged angles fit the scans only about the opposite of the given table "
                  "axis: the table turns the other way; registering about ({:.4f}, {:.4f}, {:.4f})",
                  pc.axis.x(), pc.axis.y(), pc.axis.z());
      }
      axis = pc.axis;
      axis_sign_known = true;
    }
    for (const PriorCheck& c : pc.checks)
      if (c.contradicts)
        log->warn("scans {} and {}: their tagged angles ({:.2f}, {:.2f} deg) disagree by {:.1f} "
                  "deg with a confident global result (overlap {:.2f}, RMS {:.3f} mm)",
                  c.source, c.target, angles_deg[c.source], angles_deg[c.target],
                  c.disagreement_deg, c.global_overlap, c.global_rms * 1e3);
    out.prior_checks = pc.checks;
    rejected = pc.rejected;
  }
  for (int i = 0; i < n; ++i) {
    out.scans[i].prior_rejected = tagged[i] && rejected[i];
    if (out.scans[i].prior_rejected)
      log->warn("scan {}: its tagged angle is not trusted; placing it by global registration", i);
  }
  auto trusted = [&](int i) { return tagged[i] && !rejected[i]; };

  // Scans placed from their angles: scan 0 and, when its own angle is trusted, every scan with a
  // trusted angle, in table-angle order.
  auto rel = [&](int i) {
    double a = std::fmod(angles_deg[i] - angles_deg[0], 360.0);
    return a < 0 ? a + 360.0 : a;
  };
  std::vector<int> tagged_order{0};
  if (trusted(0))
    for (int i = 1; i < n; ++i)
      if (trusted(i)) tagged_order.push_back(i);
  std::stable_sort(tagged_order.begin() + 1, tagged_order.end(),
                   [&](int a, int b) { return rel(a) < rel(b); });
  // The placement order (scan 0 first); centre_from reads scan 0 as order[0].
  std::vector<int> order{0};

  std::vector<Eigen::Matrix4d> world(n, Eigen::Matrix4d::Identity());
  // The scans placed so far, in the world frame, at every level: each new scan is registered
  // against all of them, which overlaps it far more than its neighbour alone.
  std::vector<Cloud> placed(o.levels.size());
  auto place = [&](int i) {
    for (std::size_t l = 0; l < placed.size(); ++l) {
      Cloud c = *pyr[i].level[l];
      c.Transform(world[i]);
      placed[l] += c;
    }
  };
  place(order[0]);
  out.scans[0].placement = ScanPlacement::kReference;

  // Table centre estimates (world frame) from the scans placed so far: world_from_i turns about
  // the axis through c, so (I - R_i) c = t_i across the axis. Scans turned by less than 20 deg
  // fix c poorly and are left out; the axial component is pinned to scan 0's centroid.
  auto centre_from = [&](const std::vector<int>& ids, const Eigen::Vector3d& axis,
                         Eigen::Vector3d& c) {
    Eigen::MatrixXd a(3 * ids.size() + 1, 3);
    Eigen::VectorXd b(3 * ids.size() + 1);
    int rows = 0;
    for (int i : ids) {
      const Eigen::Matrix3d r = world[i].block<3, 3>(0, 0);
      if (Eigen::AngleAxisd(r).angle() < 20.0 * kDeg) continue;
      a.block<3, 3>(rows, 0) = Eigen::Matrix3d::Identity() - r;
      b.segment<3>(rows) = world[i].block<3, 1>(0, 3);
      rows += 3;
    }
    if (rows == 0) return false;
    a.row(rows) = axis.transpose();
    b(rows) = axis.dot(pyr[order[0]].centroid);
    ++rows;
    c = a.topRows(rows).colPivHouseholderQr().solve(b.head(rows));
    return true;
  };

  // Coarse sweep for scan s: priors from the table angle (about the known or estimated centre,
  // or putting its centroid on its predecessor's), each tried at every angle offset.
  struct Fit {
    Eigen::Matrix4d world_from_s = Eigen::Matrix4d::Identity();
    double score = -1.0;
    double offset = 0.0;
  };
  auto coarse = [&](int s, int prev, const Eigen::Vector3d& axis,
                    const std::vector<int>& placed_ids) {
    std::vector<std::pair<bool, Eigen::Vector3d>> centres;  // (about a centre, centre)
    if (known_centre) {
      centres.push_back({true, o.axis_point});
    } else {
      centres.push_back({false, Eigen::Vector3d::Zero()});
      Eigen::Vector3d c;
      if (centre_from(placed_ids, axis, c)) centres.push_back({true, c});
      if (placed_ids.size() > 1 && centre_from({placed_ids.back()}, axis, c))
        centres.push_back({true, c});
    }
    // Each candidate prior refined by ICP at the first level; a result turned beyond the bound
    // has slid off. When every one slides, again with the next level's tighter correspondence
    // distance, and at last the best unrefined prior (the finer levels start from it).
    std::vector<double> distances{l0.max_distance};
    if (o.levels.size() > 1) distances.push_back(o.levels[1].max_distance);
    Fit raw;
    for (double dist : distances) {
      IcpLevel lv = l0;
      lv.max_distance = dist;
      Fit best;
      for (const auto& [about_centre, c] : centres) {
        for (double off : o.angle_offsets_deg) {
          const Eigen::Matrix4d init =
              about_centre
                  ? Rotation(axis, angles_deg[order[0]] - angles_deg[s] + off, c, c)
                  : Eigen::Matrix4d(world[prev] * Rotation(axis, angles_deg[prev] - angles_deg[s] + off,
                                                           pyr[s].centroid, pyr[prev].centroid));
          if (const double sc = Overlap(*pyr[s].level[0], placed[0], eval_dist, init); sc > raw.score)
            raw = {init, sc, off};
          const auto r = Icp(*pyr[s].level[0], placed[0], lv, init);
          const double score = Overlap(*pyr[s].level[0], placed[0], eval_dist, r.transformation_);
          const Pose3 moved(Eigen::Matrix4d(init.inverse() * r.transformation_));
          if (RotationAngleDeg(moved) <= o.max_coarse_turn_deg && score > best.score)
            best = {r.transformation_, score, off};
        }
      }
      if (best.score >= 0.0) return best;
      log->debug("scan {}: every coarse fit at {:.1f} mm turned more than {:.0f} deg", s,
                 dist * 1e3, o.max_coarse_turn_deg);
    }
    log->warn("scan {}: every coarse fit slid off its prior; starting from the best prior", s);
    return raw;
  };

  // The axis sign, when neither given nor told by the global results: the one under which the
  // first neighbour overlaps best.
  if (!axis_sign_known && tagged_order.size() >= 2) {
    const Fit plus = coarse(tagged_order[1], 0, axis, {});
    const Fit minus = coarse(tagged_order[1], 0, -axis, {});
    log->debug("axis sign test: overlap {:.3f} (+) vs {:.3f} (-)", plus.score, minus.score);
    if (minus.score > plus.score) axis = -axis;
  }
  out.axis = axis;
  // Pose-graph odometry edges (source, target): each scan with the one it was placed against.
  std::set<std::pair<int, int>> odometry;
  std::vector<int> placed_ids;  // placed from their angles, after scan 0
  std::vector<bool> is_placed(n, false);
  is_placed[0] = true;
  // The placed scan with a trusted angle nearest to s's, and how far (degrees).
  auto nearest_tagged = [&](int s) {
    std::pair<int, double> best{-1, 1e9};
    for (int i : tagged_order) {
      const double gap = std::abs(std::remainder(angles_deg[s] - angles_deg[i], 360.0));
      if (is_placed[i] && gap < best.second) best = {i, gap};
    }
    return best;
  };
  auto place_tagged = [&](int s, int prev) {
    Fit f = coarse(s, prev, axis, placed_ids);
    for (int l = 1; l <= last; ++l)
      f.world_from_s = Icp(*pyr[s].level[l], placed[l], o.levels[l], f.world_from_s).transformation_;
    world[s] = f.world_from_s;
    out.offsets_deg[s] = f.offset;
    out.scans[s].placement = ScanPlacement::kTaggedPrior;
    out.scans[s].placement_overlap = Overlap(*pyr[s].level[0], placed[0], eval_dist, world[s]);
    log->debug("scan {}: coarse overlap {:.3f} at offset {:+.0f}", s, f.score, f.offset);
    place(s);
    placed_ids.push_back(s);
    is_placed[s] = true;
    order.push_back(s);
    odometry.insert({s, prev});
  };
  std::vector<int> deferred;
  // In angle order, each against its predecessor (the last placed one before it).
  int prev = 0;
  for (std::size_t k = 1; k < tagged_order.size(); ++k) {
    const int s = tagged_order[k];
    if (std::abs(std::remainder(angles_deg[s] - angles_deg[prev], 360.0)) > o.max_prior_gap_deg) {
      deferred.push_back(s);
      continue;
    }
    place_tagged(s, prev);
    prev = s;
  }
  const int n_tagged_placed = static_cast<int>(order.size());

  // The rest by their global pair results: repeatedly the scan whose confident result against a
  // placed scan overlaps most, refined against every placed scan.
  auto place_global = [&]() {
    const GlobalPair* best = nullptr;
    for (const GlobalPair& g : global)
      if (g.confident && is_placed[g.source] != is_placed[g.target] &&
          (!best || g.overlap > best->overlap))
        best = &g;
    if (!best) return false;
    const bool source_new = !is_placed[best->source];
    const int u = source_new ? best->source : best->target;
    const int p = source_new ? best->target : best->source;
    const Eigen::Matrix4d p_from_u = source_new ? best->target_from_source.matrix()
                                                : best->target_from_source.inverse().matrix();
    const Eigen::Matrix4d init = world[p] * p_from_u;
    Eigen::Matrix4d w = init;
    for (int l = 0; l <= last; ++l)
      w = Icp(*pyr[u].level[l], placed[l], o.levels[l], w).transformation_;
    // Against all placed scans the pose should move little from the pair result; one that turns
    // far has slid into a wrong fit elsewhere, and the pair result stands.
    if (RotationAngleDeg(Pose3(Eigen::Matrix4d(init.inverse() * w))) > o.max_coarse_turn_deg) {
      log->warn("scan {}: refining its global pose against the placed scans turned it more than "
                "{:.0f} deg; keeping the pair result", u, o.max_coarse_turn_deg);
      w = init;
    }
    world[u] = w;
    ScanRegistration& sr = out.scans[u];
    sr.placement = ScanPlacement::kGlobal;
    sr.placed_against = p;
    sr.global_overlap = best->overlap;
    sr.placement_overlap = Overlap(*pyr[u].level[0], placed[0], eval_dist, world[u]);
    log->info("scan {}: placed globally against scan {} (pair overlap {:.2f}, RMS {:.3f} mm)", u,
              p, best->overlap, best->rms * 1e3);
    place(u);
    is_placed[u] = true;
    order.push_back(u);
    odometry.insert({u, p});
    return true;
  };
  // Global placements first; a deferred tagged scan (the nearest to a placed one first) when none
  // is left, as it may join scans only it overlaps.
  for (;;) {
    while (place_global()) {
    }
    int next = -1;
    std::pair<int, double> next_prev{-1, 1e9};
    for (int s : deferred)
      if (!is_placed[s])
        if (const auto np = nearest_tagged(s); np.first >= 0 && np.second < next_prev.second) {
          next = s;
          next_prev = np;
        }
    if (next < 0) break;
    place_tagged(next, next_prev.first);
  }
  for (int i = 0; i < n; ++i)
    if (!is_placed[i])
      log->warn("scan {}: no confident global result joins it to the placed scans; left out", i);
  const int m = static_cast<int>(order.size());
  if (m < 2)
    throw Error("registration: no scan could be joined to scan 0 (no tagged angle to trust and "
                "no confident global result)");

  // The pose graph over the placed scans (node k = order[k]): every pair that overlaps,
  // registered pairwise from the placed poses; odometry edges as above, with the wrap of the
  // scans placed by angle, the rest uncertain loops.
  reg::PoseGraph graph;
  for (int k = 0; k < m; ++k) graph.nodes_.emplace_back(world[order[k]]);
  struct Edge {
    int s, t;
    bool neighbours;
    Eigen::Matrix4d t_from_s;
  };
  std::vector<Edge> edges;
  for (int a = 0; a < m; ++a) {
    for (int b = a + 1; b < m; ++b) {
      const int s = order[b], t = order[a];
      const bool odo = odometry.count({s, t}) > 0 || odometry.count({t, s}) > 0;
      const bool wrap = o.close_loop && n_tagged_placed >= 3 && a == 0 && b == n_tagged_placed - 1;
      Eigen::Matrix4d t_from_s = world[t].inverse() * world[s];
      t_from_s = Icp(*pyr[s].level[last], *pyr[t].level[last], fine, t_from_s).transformation_;
      const double ov = Overlap(*pyr[s].level[last], *pyr[t].level[last], fine.max_distance,
                                t_from_s);
      if (!(odo || ov >= o.min_loop_overlap || (wrap && ov > 0.0))) continue;
      edges.push_back({s, t, odo || wrap, t_from_s});
      const Eigen::Matrix6d info = reg::GetInformationMatrixFromPointClouds(
          *pyr[s].level[last], *pyr[t].level[last], fine.max_distance, t_from_s);
      graph.edges_.emplace_back(b, a, t_from_s, info, !odo);
    }
  }
  if (o.global_optimisation && edges.size() > std::size_t(m - 1)) {
    reg::GlobalOptimization(graph, reg::GlobalOptimizationLevenbergMarquardt(),
                            reg::GlobalOptimizationConvergenceCriteria(),
                            reg::GlobalOptimizationOption(fine.max_distance, 0.25, 1.0, 0));
    const Eigen::Matrix4d w0_inv = graph.nodes_[0].pose_.inverse();
    for (int k = 0; k < m; ++k) world[order[k]] = w0_inv * graph.nodes_[k].pose_;
  }

  // Multi-view ICP over the placed scans (order[0] = scan 0 stays fixed).
  {
    std::vector<ScanCloud> sub;
    std::vector<Pose3> poses;
    for (int i : order) {
      sub.push_back(scans[i]);
      poses.push_back(Pose3(world[i]));
    }
    out.multiview = RefineMultiView(sub, poses, o.multiview);
    for (int k = 0; k < m; ++k) world[order[k]] = poses[k].matrix();
  }
  for (int i = 0; i < n; ++i) {
    Pose3 p = Pose3::Identity();
    p.linear() = world[i].block<3, 3>(0, 0);
    p.translation() = world[i].block<3, 1>(0, 3);
    out.world_from_scan.push_back(p);
  }
  // Every confident global result must agree with the final poses: one that does not means two
  // fits of the same scans, each confident, and no way here to tell which is right.
  for (const GlobalPair& g : global) {
    if (!g.confident || !is_placed[g.source] || !is_placed[g.target]) continue;
    const Pose3 final_t_from_s = out.world_from_scan[g.target].inverse() * out.world_from_scan[g.source];
    const double deg = RotationAngleDeg(final_t_from_s.inverse() * g.target_from_source);
    if (deg > o.max_prior_disagreement_deg)
      throw Error("registration is ambiguous: the final poses of scans " + std::to_string(g.source) +
                  " and " + std::to_string(g.target) + " differ by " + std::to_string(int(deg)) +
                  " deg from a confident global result (overlap " +
                  std::to_string(int(100 * g.overlap)) + " %)",
                  Code::kFault);
  }
  // Residuals under the final poses, point-to-plane, the multi-view stage's thinned points
  // against full resolution: the graph's pairs, and each placed scan against all the others.
  {
    std::vector<CloudPtr> full(n);
    std::vector<std::unique_ptr<open3d::geometry::KDTreeFlann>> tree(n);
    for (int i : order) {
      full[i] = o3d::ToPointCloud(scans[i]);
      tree[i] = std::make_unique<open3d::geometry::KDTreeFlann>(*full[i]);
    }
    const double dist = o.multiview.max_distance;
    for (const auto& ed : edges) {
      const CloudPtr thin = o3d::Downsample(*full[ed.s], o.multiview.voxel);
      PairResidual r = Residual(*thin, *full[ed.t], *tree[ed.t],
                                world[ed.t].inverse() * world[ed.s], dist);
      r.source = ed.s;
      r.target = ed.t;
      r.neighbours = ed.neighbours;
      out.pairs.push_back(r);
    }
    for (int i : order) {
      const CloudPtr thin = o3d::Downsample(*full[i], o.multiview.voxel);
      std::vector<Eigen::Matrix4d> t_from_i;
      std::vector<int> others;
      for (int j : order)
        if (j != i) {
          others.push_back(j);
          t_from_i.push_back(world[j].inverse() * world[i]);
        }
      const ScanResidual sr = ResidualAgainstAll(*thin, full, tree, others, t_from_i, dist);
      out.scans[i].overlap = sr.overlap;
      out.scans[i].rms = sr.rms;
    }
  }
  // The table axis as the poses show it: each scan's rotation vector, signed by its nominal
  // turn (a0 - a, wrapped), averaged; without tagged turns, signed to agree with the axis the
  // registration used. The turn angles are reported against it.
  {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i : order) {
      if (i == 0 || !trusted(i) || !trusted(0)) continue;
      const double nominal = std::remainder(angles_deg[0] - angles_deg[i], 360.0);
      const Eigen::AngleAxisd aa(Eigen::Matrix3d(world[i].block<3, 3>(0, 0)));
      // A half turn's axis has no sign of its own (and the nominal's sign flips at 180): left out.
      if (std::abs(nominal) < 1.0 || std::abs(nominal) > 170.0 || aa.angle() < 1e-6 ||
          aa.angle() > 170.0 * kDeg)
        continue;
      sum += (nominal > 0 ? 1.0 : -1.0) * aa.angle() * aa.axis();
    }
    if (sum.norm() == 0) {
      for (int i : order) {
        const Eigen::AngleAxisd aa(Eigen::Matrix3d(world[i].block<3, 3>(0, 0)));
        if (aa.angle() < 1e-6 || aa.angle() > 170.0 * kDeg) continue;  // half turns: no sign
        sum += (aa.axis().dot(axis) >= 0 ? 1.0 : -1.0) * aa.angle() * aa.axis();
      }
    }
    if (sum.norm() > 0) out.axis = sum.normalized();
    out.turn_deg.assign(n, std::numeric_limits<double>::quiet_NaN());
    for (int i : order) {
      const Eigen::AngleAxisd aa(Eigen::Matrix3d(world[i].block<3, 3>(0, 0)));
      out.turn_deg[i] = aa.angle() / kDeg * (aa.axis().dot(out.axis) >= 0 ? 1.0 : -1.0);
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace er
