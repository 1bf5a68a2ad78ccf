// Normals from the organised grid. Written here rather than with Open3D's EstimateNormals
// because only the grid knows which neighbours are across a depth jump.
#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "host/reconstruct/scan_cloud.h"

namespace er {
namespace {

double MedianStep(const RangeScan& scan, int dr, int dc) {
  std::vector<double> d;
  d.reserve(scan.ValidCount());
  for (int r = 0; r + dr < scan.rows; ++r) {
    for (int c = 0; c + dc < scan.cols; ++c) {
      const std::size_t a = scan.Index(r, c), b = scan.Index(r + dr, c + dc);
      if (scan.valid[a] && scan.valid[b]) d.push_back((scan.points[a] - scan.points[b]).norm());
    }
  }
  if (d.empty()) return 0.0;
  auto mid = d.begin() + d.size() / 2;
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

}  // namespace

std::vector<std::uint8_t> GridEdgeMask(const RangeScan& scan, const ScanCloudOptions& o,
                                       double sr, double sc) {
  // A cell is an edge cell when a 4-neighbour is empty or across a depth jump; then the mask
  // grows by edge_margin - 1 cells.
  std::vector<std::uint8_t> edge(scan.points.size(), 0);
  if (o.edge_margin == 0) return edge;
  for (int r = 0; r < scan.rows; ++r) {
    for (int c = 0; c < scan.cols; ++c) {
      const std::size_t i = scan.Index(r, c);
      if (!scan.valid[i]) continue;
      const int dr[4] = {-1, 1, 0, 0}, dc[4] = {0, 0, -1, 1};
      for (int k = 0; k < 4 && !edge[i]; ++k) {
        const int rr = r + dr[k], cc = c + dc[k];
        if (rr < 0 || rr >= scan.rows || cc < 0 || cc >= scan.cols) {
          edge[i] = 1;
          continue;
        }
        const std::size_t j = scan.Index(rr, cc);
        const double limit = o.max_gap_factor * (dr[k] != 0 ? sr : sc);
        if (!scan.valid[j] || (scan.points[j] - scan.points[i]).norm() > limit) edge[i] = 1;
      }
    }
  }
  for (int grow = 1; grow < o.edge_margin; ++grow) {
    std::vector<std::uint8_t> next = edge;
    for (int r = 0; r < scan.rows; ++r)
      for (int c = 0; c < scan.cols; ++c) {
        const std::size_t i = scan.Index(r, c);
        if (!scan.valid[i] || edge[i]) continue;
        if ((r > 0 && edge[i - scan.cols]) || (r + 1 < scan.rows && edge[i + scan.cols]) ||
            (c > 0 && edge[i - 1]) || (c + 1 < scan.cols && edge[i + 1]))
          next[i] = 1;
      }
    edge.swap(next);
  }
  return edge;
}

Status ScanCloudOptions::Check() const {
  if (normal_window < 1 || normal_window > 10)
    return {Code::kInvalidArgument, "normal_window must be in 1..10"};
  if (edge_margin < 0 || edge_margin > 10)
    return {Code::kInvalidArgument, "edge_margin must be in 0..10"};
  if (!(max_gap_factor > 0.0)) return {Code::kInvalidArgument, "max_gap_factor must be > 0"};
  if (min_neighbours < 2) return {Code::kInvalidArgument, "min_neighbours must be >= 2"};
  if (!(max_grazing_deg > 0.0 && max_grazing_deg <= 90.0))
    return {Code::kInvalidArgument, "max_grazing_deg must be in (0, 90]"};
  if (!perspective && !(view_direction.norm() > 0.0))
    return {Code::kInvalidArgument, "view_direction must be non-zero"};
  if (outlier_neighbours < 0) return {Code::kInvalidArgument, "outlier_neighbours must be >= 0"};
  if (outlier_neighbours > 0 && !(outlier_std_ratio > 0.0))
    return {Code::kInvalidArgument, "outlier_std_ratio must be > 0"};
  return Status::Ok();
}

Eigen::Vector3d ScanCloud::Centroid() const {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& p : points) s += p;
  return points.empty() ? s : Eigen::Vector3d(s / double(points.size()));
}

std::vector<Eigen::Vector3d> GridNormals(const RangeScan& scan, const ScanCloudOptions& o,
                                         double* row_spacing, double* col_spacing) {
  const double sr = MedianStep(scan, 1, 0), sc = MedianStep(scan, 0, 1);
  if (row_spacing) *row_spacing = sr;
  if (col_spacing) *col_spacing = sc;
  const Eigen::Vector3d view = o.view_direction.normalized();
  std::vector<Eigen::Vector3d> normals(scan.points.size(), Eigen::Vector3d::Zero());
  const int w = o.normal_window;
  std::vector<Eigen::Vector3d> nb;
  for (int r = 0; r < scan.rows; ++r) {
    for (int c = 0; c < scan.cols; ++c) {
      const std::size_t i = scan.Index(r, c);
      if (!scan.valid[i]) continue;
      const Eigen::Vector3d p = scan.points[i].cast<double>();
      nb.clear();
      nb.push_back(p);
      for (int dr = -w; dr <= w; ++dr) {
        const int rr = r + dr;
        if (rr < 0 || rr >= scan.rows) continue;
        for (int dc = -w; dc <= w; ++dc) {
          const int cc = c + dc;
          if ((dr == 0 && dc == 0) || cc < 0 || cc >= scan.cols) continue;
          const std::size_t j = scan.Index(rr, cc);
          if (!scan.valid[j]) continue;
          const Eigen::Vector3d q = scan.points[j].cast<double>();
          const double limit = o.max_gap_factor * std::hypot(dr * sr, dc * sc);
          if ((q - p).norm() <= limit) nb.push_back(q);
        }
      }
      if (static_cast<int>(nb.size()) - 1 < o.min_neighbours) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& q : nb) mean += q;
      mean /= double(nb.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& q : nb) cov += (q - mean) * (q - mean).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(cov);
      const Eigen::Vector3d ev = es.eigenvalues();  // ascending
      // Neighbours along one line (a one-cell-wide strip) fix no plane. (Grazing windows are
      // elongated too, by cos^2 of the angle: 0.01 lets the grazing filter decide up to 84 deg.)
      if (!(ev(1) > 0.01 * ev(2))) continue;
      Eigen::Vector3d n = es.eigenvectors().col(0).normalized();
      const Eigen::Vector3d to_scanner = o.perspective ? Eigen::Vector3d(-p.normalized()) : view;
      if (n.dot(to_scanner) < 0) n = -n;
      normals[i] = n;
    }
  }
  return normals;
}

}  // namespace er
