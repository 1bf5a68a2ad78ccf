#include "host/reconstruct/laser_agreement.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Eigenvalues>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>

namespace er {
namespace {

// Each laser's points in the world frame, the table left out.
std::map<int, open3d::geometry::PointCloud> WorldPointsByLaser(const std::vector<LaserProfile>& profiles,
                                                               const Pose3& cam_from_table, double table_margin) {
  std::map<int, open3d::geometry::PointCloud> out;
  const Pose3 table_from_cam = cam_from_table.inverse();
  for (const LaserProfile& p : profiles) {
    const Pose3 world_from_table = TableFromWorld(p.angle_deg).inverse();
    open3d::geometry::PointCloud& pcd = out[p.laser];
    for (const Eigen::Vector3d& x : p.points_cam) {
      const Eigen::Vector3d t = table_from_cam * x;
      if (t.allFinite() && t.z() > table_margin) pcd.points_.push_back(world_from_table * t);
    }
  }
  return out;
}

// Distances of from's points to the local planes of to's points, where to has a surface there.
void DistancesToSurface(const open3d::geometry::PointCloud& from, const open3d::geometry::PointCloud& to,
                        const LaserAgreementOptions& o, std::vector<double>& out) {
  if (from.points_.empty() || to.points_.size() < static_cast<std::size_t>(o.min_neighbours)) return;
  const open3d::geometry::KDTreeFlann tree(to);
  std::vector<int> idx;
  std::vector<double> d2;
  for (const Eigen::Vector3d& p : from.points_) {
    if (tree.SearchRadius(p, o.radius, idx, d2) < o.min_neighbours) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int i : idx) mean += to.points_[i];
    mean /= static_cast<double>(idx.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int i : idx) {
      const Eigen::Vector3d q = to.points_[i] - mean;
      cov += q * q.transpose();
    }
    cov /= static_cast<double>(idx.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    // Eigenvalues ascending: the normal is the first vector; one stripe alone has no second extent.
    if (std::sqrt(std::max(es.eigenvalues()(1), 0.0)) < o.min_spread) continue;
    out.push_back(std::abs(es.eigenvectors().col(0).dot(p - mean)));
  }
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

Status LaserAgreementOptions::Check() const {
  if (!(radius > 0.0)) return {Code::kInvalidArgument, "laser agreement radius must be > 0"};
  if (min_neighbours < 3) return {Code::kInvalidArgument, "laser agreement min_neighbours must be >= 3"};
  if (!(min_spread >= 0.0)) return {Code::kInvalidArgument, "laser agreement min_spread must be >= 0"};
  if (!(table_margin >= 0.0)) return {Code::kInvalidArgument, "laser agreement table_margin must be >= 0"};
  return Status::Ok();
}

std::vector<LaserPairAgreement> MeasureLaserAgreement(const std::vector<LaserProfile>& profiles,
                                                      const Pose3& cam_from_table, const LaserAgreementOptions& o) {
  ThrowIfError(o.Check());
  const auto by_laser = WorldPointsByLaser(profiles, cam_from_table, o.table_margin);
  std::vector<LaserPairAgreement> out;
  for (auto a = by_laser.begin(); a != by_laser.end(); ++a)
    for (auto b = std::next(a); b != by_laser.end(); ++b) {
      std::vector<double> d;
      DistancesToSurface(a->second, b->second, o, d);
      DistancesToSurface(b->second, a->second, o, d);
      LaserPairAgreement r;
      r.laser_a = a->first;
      r.laser_b = b->first;
      r.points = d.size();
      r.median = Quantile(d, 0.5);
      r.p95 = Quantile(d, 0.95);
      out.push_back(r);
    }
  return out;
}

}  // namespace er
