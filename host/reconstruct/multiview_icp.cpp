#include "host/reconstruct/multiview_icp.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <Eigen/Dense>
#include <open3d/geometry/KDTreeFlann.h>

#include "common/log.h"
#include "host/reconstruct/o3d_util.h"

namespace er {
namespace {

// Normal-equation blocks of one scan's matches: rows (i, j) of the 6n x 6n system.
struct Accum {
  Eigen::MatrixXd h;
  Eigen::VectorXd b;
  double sq = 0.0;
  std::size_t count = 0;
};

}  // namespace

Status MultiViewOptions::Check() const {
  if (voxel < 0.0) return {Code::kInvalidArgument, "voxel must be >= 0"};
  if (!(max_distance > 0.0)) return {Code::kInvalidArgument, "max_distance must be > 0"};
  if (!(max_normal_deg > 0.0 && max_normal_deg <= 180.0))
    return {Code::kInvalidArgument, "max_normal_deg must be in (0, 180]"};
  if (iterations < 0) return {Code::kInvalidArgument, "iterations must be >= 0"};
  if (!(tolerance >= 0.0)) return {Code::kInvalidArgument, "tolerance must be >= 0"};
  if (threads < 0) return {Code::kInvalidArgument, "threads must be >= 0"};
  return Status::Ok();
}

MultiViewReport RefineMultiView(const std::vector<ScanCloud>& scans,
                                std::vector<Pose3>& world, const MultiViewOptions& o) {
  ThrowIfError(o.Check());
  if (scans.size() != world.size()) throw Error("one pose per scan is needed");
  const int n = static_cast<int>(scans.size());
  MultiViewReport rep;
  if (n < 2 || o.iterations == 0) return rep;

  // Trees over each scan's full-resolution points in its own frame (built once); queries are
  // carried into that frame.
  std::vector<std::shared_ptr<open3d::geometry::PointCloud>> full(n), query(n);
  std::vector<std::unique_ptr<open3d::geometry::KDTreeFlann>> tree(n);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    full[i] = o3d::ToPointCloud(scans[i]);
    query[i] = o3d::Downsample(*full[i], o.voxel);
    tree[i] = std::make_unique<open3d::geometry::KDTreeFlann>(*full[i]);
    centre += world[i] * scans[i].Centroid();
  }
  // Linearise about the scans' middle so rotation and translation are not tangled.
  centre /= n;
  const double max_d2 = o.max_distance * o.max_distance;
  const double cos_n = std::cos(o.max_normal_deg * M_PI / 180.0);
  const int threads = std::max(1, std::min(n, o.threads > 0
                                                  ? o.threads
                                                  : int(std::thread::hardware_concurrency())));
  const int dim = 6 * n;

  for (int it = 0; it < o.iterations; ++it) {
    std::vector<Accum> acc(threads);
    auto work = [&](int worker) {
      Accum& a = acc[worker];
      a.h = Eigen::MatrixXd::Zero(dim, dim);
      a.b = Eigen::VectorXd::Zero(dim);
      std::vector<int> idx(1);
      std::vector<double> d2(1);
      Eigen::Matrix<double, 12, 1> jac;
      for (int i = worker; i < n; i += threads) {
        for (int j = 0; j < n; ++j) {
          if (j == i) continue;
          const Pose3 j_from_i = world[j].inverse() * world[i];
          for (std::size_t k = 0; k < query[i]->points_.size(); ++k) {
            const Eigen::Vector3d pj = j_from_i * query[i]->points_[k];
            if (tree[j]->SearchKNN(pj, 1, idx, d2) < 1 || d2[0] > max_d2) continue;
            const Eigen::Vector3d nq = full[j]->normals_[idx[0]];
            if (nq.dot(j_from_i.linear() * query[i]->normals_[k]) < cos_n) continue;
            // Residual in the world frame, about `centre`.
            const Eigen::Vector3d xi = world[i] * query[i]->points_[k] - centre;
            const Eigen::Vector3d xj = world[j] * full[j]->points_[idx[0]] - centre;
            const Eigen::Vector3d nw = world[j].linear() * nq;
            const double r = nw.dot(xi - xj);
            jac.head<3>() = xi.cross(nw);
            jac.segment<3>(3) = nw;
            jac.segment<3>(6) = -xj.cross(nw);
            jac.tail<3>() = -nw;
            const int bi = 6 * i, bj = 6 * j;
            a.h.block<6, 6>(bi, bi) += jac.head<6>() * jac.head<6>().transpose();
            a.h.block<6, 6>(bj, bj) += jac.tail<6>() * jac.tail<6>().transpose();
            a.h.block<6, 6>(bi, bj) += jac.head<6>() * jac.tail<6>().transpose();
            a.h.block<6, 6>(bj, bi) += jac.tail<6>() * jac.head<6>().transpose();
            a.b.segment<6>(bi) += jac.head<6>() * r;
            a.b.segment<6>(bj) += jac.tail<6>() * r;
            a.sq += r * r;
            ++a.count;
          }
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& t : pool) t.join();
    Accum total = std::move(acc[0]);
    for (int t = 1; t < threads; ++t) {
      total.h += acc[t].h;
      total.b += acc[t].b;
      total.sq += acc[t].sq;
      total.count += acc[t].count;
    }
    rep.iterations = it + 1;
    rep.matches = total.count;
    rep.rms = total.count ? std::sqrt(total.sq / total.count) : 0.0;
    if (total.count < 6) break;
    // Scan 0 is the world: solve for the others only.
    const int m = dim - 6;
    const Eigen::VectorXd x =
        total.h.bottomRightCorner(m, m).ldlt().solve(-total.b.tail(m));
    if (!x.allFinite()) break;
    double step = 0.0;
    for (int i = 1; i < n; ++i) {
      const Eigen::Matrix<double, 6, 1> xi = x.segment<6>(6 * (i - 1));
      Pose3 delta = Pose3::Identity();
      const double angle = xi.head<3>().norm();
      if (angle > 0) delta.linear() = Eigen::AngleAxisd(angle, xi.head<3>() / angle).matrix();
      delta.translation() = xi.tail<3>();
      // x' = R (x - centre) + centre + v
      Pose3 about = Pose3::Identity();
      about.linear() = delta.linear();
      about.translation() = centre - delta.linear() * centre + delta.translation();
      world[i] = about * world[i];
      step = std::max({step, angle, xi.tail<3>().norm()});
    }
    Log("reconstruct")->debug("multiview iteration {}: {} matches, rms {:.4f} mm, step {:.2e}", it,
                              total.count, rep.rms * 1e3, step);
    if (step < o.tolerance) break;
  }
  return rep;
}

}  // namespace er
