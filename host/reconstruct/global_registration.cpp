// Global pair registration on Open3D 0.16: ComputeFPFHFeature, RegistrationRANSACBasedOnFeature
// Matching with the edge-length and distance checkers, then RegistrationICP (point-to-plane).
#include "host/reconstruct/global_registration.h"

#include <algorithm>
#include <cmath>

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>
#include <open3d/utility/Random.h>

#include "host/reconstruct/o3d_util.h"

namespace er {
namespace {

namespace reg = open3d::pipelines::registration;
using Cloud = open3d::geometry::PointCloud;
using CloudPtr = std::shared_ptr<Cloud>;

struct Prepared {
  CloudPtr coarse;  // at voxel, with features
  CloudPtr fine;    // at refine_voxel
  std::shared_ptr<reg::Feature> fpfh;
};

// Point-to-plane RMS and match fraction of source (moved by t_from_s) against target.
std::pair<double, double> OverlapRms(const Cloud& source, const Cloud& target,
                                     const Eigen::Matrix4d& t_from_s, double max_distance) {
  const reg::RegistrationResult r =
      reg::EvaluateRegistration(source, target, max_distance, t_from_s);
  double sq = 0.0;
  for (const auto& c : r.correspondence_set_) {
    const Eigen::Vector3d p = (t_from_s * source.points_[c(0)].homogeneous()).head<3>();
    const double e = target.normals_[c(1)].dot(p - target.points_[c(1)]);
    sq += e * e;
  }
  const double n = static_cast<double>(r.correspondence_set_.size());
  return {r.fitness_, n > 0 ? std::sqrt(sq / n) : 0.0};
}

}  // namespace

Status GlobalRegistrationOptions::Check() const {
  if (!(voxel > 0.0) || !(refine_voxel > 0.0))
    return {Code::kInvalidArgument, "voxel and refine_voxel must be > 0"};
  if (!(feature_radius > voxel) || feature_max_neighbours < 10)
    return {Code::kInvalidArgument, "feature_radius must exceed voxel, feature_max_neighbours "
                                    "must be >= 10"};
  if (!(ransac_distance > 0.0) || !(coarse_refine_distance > 0.0) || !(refine_distance > 0.0))
    return {Code::kInvalidArgument, "ransac_distance, coarse_refine_distance and "
                                    "refine_distance must be > 0"};
  if (!(edge_length_similarity > 0.0 && edge_length_similarity < 1.0))
    return {Code::kInvalidArgument, "edge_length_similarity must be in (0, 1)"};
  if (max_iterations < 1 || !(confidence > 0.0 && confidence <= 1.0))
    return {Code::kInvalidArgument, "max_iterations must be >= 1, confidence in (0, 1]"};
  if (refine_iterations < 1) return {Code::kInvalidArgument, "refine_iterations must be >= 1"};
  if (!(min_overlap > 0.0 && min_overlap <= 1.0) || !(max_rms > 0.0))
    return {Code::kInvalidArgument, "min_overlap must be in (0, 1], max_rms > 0"};
  return Status::Ok();
}

std::vector<GlobalPair> RegisterPairsGlobally(const std::vector<ScanCloud>& scans,
                                              const std::vector<std::pair<int, int>>& pairs,
                                              const GlobalRegistrationOptions& o) {
  ThrowIfError(o.Check());
  const int n = static_cast<int>(scans.size());
  for (const auto& [s, t] : pairs)
    if (s < 0 || t < 0 || s >= n || t >= n || s == t)
      throw Error("global registration: bad scan pair " + std::to_string(s) + ", " +
                  std::to_string(t));
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Warning);

  std::vector<Prepared> prep(n);
  auto prepare = [&](int i) {
    if (prep[i].coarse) return;
    if (scans[i].points.empty()) throw Error("scan " + std::to_string(i) + " has no points");
    const CloudPtr full = o3d::ToPointCloud(scans[i]);
    prep[i].coarse = o3d::Downsample(*full, o.voxel);
    prep[i].fine = o3d::Downsample(*full, o.refine_voxel);
    prep[i].fpfh = reg::ComputeFPFHFeature(
        *prep[i].coarse,
        open3d::geometry::KDTreeSearchParamHybrid(o.feature_radius, o.feature_max_neighbours));
  };

  const reg::CorrespondenceCheckerBasedOnEdgeLength edge_check(o.edge_length_similarity);
  const reg::CorrespondenceCheckerBasedOnDistance distance_check(o.ransac_distance);
  const std::vector<std::reference_wrapper<const reg::CorrespondenceChecker>> checkers{
      edge_check, distance_check};

  std::vector<GlobalPair> out;
  for (const auto& [s, t] : pairs) {
    prepare(s);
    prepare(t);
    const Prepared& ps = prep[s];
    const Prepared& pt = prep[t];
    open3d::utility::random::Seed(o.seed);
    const reg::RegistrationResult ransac = reg::RegistrationRANSACBasedOnFeatureMatching(
        *ps.coarse, *pt.coarse, *ps.fpfh, *pt.fpfh, o.mutual_filter, o.ransac_distance,
        reg::TransformationEstimationPointToPoint(false), 3, checkers,
        reg::RANSACConvergenceCriteria(o.max_iterations, o.confidence));
    const reg::ICPConvergenceCriteria stop(1e-7, 1e-7, o.refine_iterations);
    Eigen::Matrix4d t_from_s =
        reg::RegistrationICP(*ps.coarse, *pt.coarse, o.coarse_refine_distance,
                             ransac.transformation_, reg::TransformationEstimationPointToPlane(),
                             stop)
            .transformation_;
    t_from_s = reg::RegistrationICP(*ps.fine, *pt.fine, o.refine_distance, t_from_s,
                                    reg::TransformationEstimationPointToPlane(), stop)
                   .transformation_;
    const auto [ov_st, rms_st] = OverlapRms(*ps.fine, *pt.fine, t_from_s, o.refine_distance);
    const auto [ov_ts, rms_ts] =
        OverlapRms(*pt.fine, *ps.fine, Eigen::Matrix4d(t_from_s.inverse()), o.refine_distance);
    GlobalPair g;
    g.source = s;
    g.target = t;
    g.target_from_source.linear() = t_from_s.block<3, 3>(0, 0);
    g.target_from_source.translation() = t_from_s.block<3, 1>(0, 3);
    g.overlap = std::max(ov_st, ov_ts);
    g.rms = ov_st >= ov_ts ? rms_st : rms_ts;
    g.confident = g.overlap >= o.min_overlap && g.rms <= o.max_rms;
    out.push_back(g);
  }
  return out;
}

}  // namespace er
