#include "host/cells/cell_builder.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>

#include "common/log.h"
#include "host/cells/coverage_mask.h"
#include "host/cells/parallel.h"

namespace er {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Rows are kept as 16-bit fixed point (1/128 of a level: far below the camera's 8-bit step),
// half the memory of float; kMissing marks an occluded value.
constexpr float kFixedScale = 128.0f;
constexpr std::uint16_t kMissing = 0xFFFF;

struct CellAccum {
  std::vector<std::uint16_t> data;  // rows x D
  std::vector<std::uint32_t> poses;
  bool any_missing = false;
};

}  // namespace

TriangleSizes MeasureTriangles(const TriMesh& mesh, std::span<const CellFrame> frames) {
  TriangleSizes s;
  const std::size_t F = mesh.faces.size();
  s.max_edge_px.assign(F, 0.0f);
  s.facing.assign(F, 0);
  s.max_px_per_m.assign(F, 0.0f);
  for (const CellFrame& fr : frames) {
    const Eigen::Matrix3f R = fr.cam_from_world.linear().cast<float>();
    const Eigen::Vector3f t = fr.cam_from_world.translation().cast<float>();
    const Eigen::Vector3f C = fr.cam_from_world.inverse().translation().cast<float>();
    const Intrinsics& K = fr.intrinsics;
    std::vector<Eigen::Vector3f> pc(mesh.vertices.size());
    for (std::size_t v = 0; v < pc.size(); ++v) pc[v] = R * mesh.vertices[v] + t;
    for (std::size_t f = 0; f < F; ++f) {
      const Eigen::Vector3i& ix = mesh.faces[f];
      const Eigen::Vector3f& v0 = mesh.vertices[ix[0]];
      if ((mesh.vertices[ix[1]] - v0).cross(mesh.vertices[ix[2]] - v0).dot(C - v0) <= 0) continue;
      Eigen::Vector2f p[3];
      bool ok = true, inside = false;
      for (int a = 0; a < 3; ++a) {
        const Eigen::Vector3f& q = pc[ix[a]];
        if (q.z() <= 1e-6f) { ok = false; break; }
        p[a] = K.ProjectT<float>(q);
        inside |= p[a].x() >= 0 && p[a].y() >= 0 && p[a].x() <= K.width && p[a].y() <= K.height;
      }
      if (!ok || !inside) continue;
      const float e = std::max({(p[1] - p[0]).norm(), (p[2] - p[1]).norm(), (p[0] - p[2]).norm()});
      s.max_edge_px[f] = std::max(s.max_edge_px[f], e);
      for (int a = 0; a < 3; ++a) {
        const float world = (mesh.vertices[ix[(a + 1) % 3]] - mesh.vertices[ix[a]]).norm();
        if (world > 0) s.max_px_per_m[f] = std::max(s.max_px_per_m[f], (p[(a + 1) % 3] - p[a]).norm() / world);
      }
      if (s.facing[f] < 0xFFFF) ++s.facing[f];
    }
  }
  return s;
}

std::vector<int> CellSides(const TriangleSizes& sizes, const CellOptions& options, double* max_edge) {
  float m = 0;
  for (float e : sizes.max_edge_px) m = std::max(m, e);
  if (max_edge) *max_edge = m;
  auto side = [&](float e) {
    return std::clamp(static_cast<int>(std::ceil(e / options.texel_px - 1e-3)), 1, options.max_side);
  };
  std::vector<int> sides(sizes.max_edge_px.size());
  for (std::size_t f = 0; f < sides.size(); ++f)
    sides[f] = options.cell_size == CellSizeMode::kFixed ? side(m) : side(sizes.max_edge_px[f]);
  return sides;
}

std::size_t ImputeMissing(Eigen::MatrixXf& X, const std::vector<std::uint8_t>& missing, int texels,
                          int iters, const EigenOptions& eigen) {
  const int M = static_cast<int>(X.rows()), D = static_cast<int>(X.cols());
  const int B = (D - texels) / 2;
  auto band = [&](int c) { return c < texels ? 0 : (c < texels + B ? 1 : 2); };
  auto miss = [&](int r, int c) { return missing[static_cast<std::size_t>(r) * D + c] != 0; };
  // Band means per row and over the cell: the fallback of a column never seen.
  std::vector<double> cell_sum(3, 0.0), cell_n(3, 0.0);
  Eigen::MatrixXd row_sum = Eigen::MatrixXd::Zero(M, 3), row_n = Eigen::MatrixXd::Zero(M, 3);
  for (int r = 0; r < M; ++r)
    for (int c = 0; c < D; ++c)
      if (!miss(r, c)) row_sum(r, band(c)) += X(r, c), row_n(r, band(c)) += 1;
  for (int b = 0; b < 3; ++b) cell_sum[b] = row_sum.col(b).sum(), cell_n[b] = row_n.col(b).sum();
  std::size_t filled = 0;
  for (int c = 0; c < D; ++c) {
    double s = 0, n = 0;
    for (int r = 0; r < M; ++r)
      if (!miss(r, c)) s += X(r, c), n += 1;
    for (int r = 0; r < M; ++r) {
      if (!miss(r, c)) continue;
      const int b = band(c);
      X(r, c) = static_cast<float>(n > 0 ? s / n
                                   : row_n(r, b) > 0 ? row_sum(r, b) / row_n(r, b)
                                   : cell_n[b] > 0 ? cell_sum[b] / cell_n[b] : (b == 0 ? 0.0 : 128.0));
      ++filled;
    }
  }
  if (filled == 0 || M < 2 || iters == 0) return filled;
  // Rows with nothing missing define the eigenspace when there are enough of them (the usual
  // case: a few rows per cell are partial); each partial row is then projected onto it from its
  // known values alone (ridge least squares) and its missing values read off the projection.
  // Without enough complete rows, every row builds the space (the mean fill biases it), and the
  // rounds repeat the projection with the refined fill.
  std::vector<int> complete, partial;
  for (int r = 0; r < M; ++r) {
    bool any = false;
    for (int c = 0; c < D && !any; ++c) any = miss(r, c);
    (any ? partial : complete).push_back(r);
  }
  const bool from_complete = complete.size() >= 3 && complete.size() >= partial.size();
  const int rounds = from_complete ? 1 : iters;
  // The mean-filled values pollute a space built from every row; a looser threshold keeps it to
  // the leading structure and the rounds then converge (as hard-impute does).
  EigenOptions loose = eigen;
  if (!from_complete) loose.eigenratio = std::min(eigen.eigenratio, 0.99);
  for (int it = 0; it < rounds; ++it) {
    Eigen::MatrixXf basis_rows;
    if (from_complete) {
      basis_rows.resize(static_cast<Eigen::Index>(complete.size()), D);
      for (std::size_t i = 0; i < complete.size(); ++i) basis_rows.row(static_cast<Eigen::Index>(i)) = X.row(complete[i]);
    }
    const CellBasis basis = CompressCell(from_complete ? basis_rows : X, loose).basis;
    const int k = basis.k();
    for (int r : partial) {
      std::vector<int> known;
      for (int c = 0; c < D; ++c)
        if (!miss(r, c)) known.push_back(c);
      auto mean_at = [&](int c) { return basis.mean.size() == 1 ? basis.mean[0] : basis.mean[c]; };
      Eigen::VectorXd g = Eigen::VectorXd::Zero(k);
      const int kk = std::min<int>(k, static_cast<int>(known.size()) / 2);
      if (kk > 0) {
        Eigen::MatrixXd A(known.size(), kk);
        Eigen::VectorXd y(known.size());
        for (std::size_t i = 0; i < known.size(); ++i) {
          for (int q = 0; q < kk; ++q) A(static_cast<Eigen::Index>(i), q) = basis.V(known[i], q);
          y(static_cast<Eigen::Index>(i)) = X(r, known[i]) - mean_at(known[i]);
        }
        Eigen::MatrixXd AtA = A.transpose() * A;
        AtA.diagonal().array() += 1e-3 * AtA.trace() / kk + 1e-9;
        g.head(kk) = AtA.ldlt().solve(A.transpose() * y);
      }
      for (int c = 0; c < D; ++c) {
        if (!miss(r, c)) continue;
        double v = mean_at(c);
        for (int q = 0; q < k; ++q) v += basis.V(c, q) * g(q);
        X(r, c) = static_cast<float>(std::clamp(v, 0.0, 255.0));
      }
    }
  }
  return filled;
}

namespace {

// The cells BuildCellSet streams: one per triangle, or one per chart.
struct CellSet {
  std::size_t count = 0;
  std::function<int(std::size_t)> dims, texels, side;
  std::function<std::size_t(std::size_t)> facing;  // frames that may give the cell a row (upper bound)
  std::function<int(std::size_t, const CellFrame&, const RgbImage&, const std::vector<float>*, std::vector<float>&,
                    std::vector<std::uint8_t>&)>
      warp;
};

void BuildCellSet(const CellSet& set, const RayCaster& caster, std::span<const CellFrame> frames,
                  const FrameLoader& load, const CellOptions& options, const EigenOptions& impute,
                  const CellSink& sink, CellBuildStats& stats) {
  auto log = Log("cells");
  const std::size_t F = set.count;

  // Cell ranges whose rows (upper bound: every facing frame) fit the budget.
  const double budget = options.memory_mb * 1024.0 * 1024.0;
  std::vector<std::size_t> starts{0};
  double bytes = 0;
  for (std::size_t f = 0; f < F; ++f) {
    const double b = 2.0 * static_cast<double>(set.facing(f)) * set.dims(f) + 96.0;
    if (bytes + b > budget && f > starts.back()) {
      starts.push_back(f);
      bytes = 0;
    }
    bytes += b;
  }
  starts.push_back(F);
  stats.passes = static_cast<int>(starts.size()) - 1;
  if (stats.passes > 1)
    log->info("cell rows exceed {:.0f} MB: {} passes over the frames", options.memory_mb, stats.passes);

  double side_sum = 0;
  for (std::size_t pass = 0; pass + 1 < starts.size(); ++pass) {
    const std::size_t a = starts[pass], b = starts[pass + 1];
    std::vector<CellAccum> acc(b - a);
    for (std::size_t f = a; f < b; ++f) acc[f - a].data.reserve(set.facing(f) * static_cast<std::size_t>(set.dims(f)));

    const auto t_warp = Clock::now();
    for (std::size_t fi = 0; fi < frames.size(); ++fi) {
      const RgbImage image = load(fi);
      std::vector<float> coverage;
      if (options.unmix_subsamples > 0) coverage = CoverageMask(caster, frames[fi], options.unmix_subsamples, options.threads);
      std::atomic<std::size_t> dropped{0}, partial{0};
      struct Scratch { std::vector<float> row; std::vector<std::uint8_t> known; };
      std::vector<Scratch> scratch(WorkerCount(options.threads));
      ParallelFor(b - a, options.threads, 64, [&](std::size_t k, int w) {
        const std::size_t f = a + k;
        if (set.facing(f) == 0) return;
        Scratch& s = scratch[w];
        const int vis = set.warp(f, frames[fi], image, coverage.empty() ? nullptr : &coverage, s.row, s.known);
        if (vis < 0) return;
        const int N = set.texels(f), D = set.dims(f);
        if (vis == 0 || vis < options.min_visible * N) {
          ++dropped;
          return;
        }
        CellAccum& c = acc[k];
        bool missing = false;
        for (int d = 0; d < D; ++d) {
          if (!s.known[d]) {
            c.data.push_back(kMissing);
            missing = true;
          } else {
            c.data.push_back(static_cast<std::uint16_t>(std::lround(std::clamp(s.row[d], 0.0f, 255.0f) * kFixedScale)));
          }
        }
        c.poses.push_back(static_cast<std::uint32_t>(fi));
        if (missing) ++partial, c.any_missing = true;
      });
      stats.rows_dropped += dropped;
      stats.rows_partial += partial;
      if (options.progress_every > 0 && ((fi + 1) % options.progress_every == 0 || fi + 1 == frames.size()))
        log->info("cells: pass {}/{}, frame {}/{} ({:.1f} s)", pass + 1, stats.passes, fi + 1,
                  frames.size(), Since(t_warp));
    }
    stats.seconds_warp += Since(t_warp);

    // Finished cells to the sink in batches: float X, occluded values imputed.
    constexpr std::size_t kBatch = 4096;
    for (std::size_t ba = a; ba < b; ba += kBatch) {
      const auto t_imp = Clock::now();
      const std::size_t bb = std::min(b, ba + kBatch);
      std::vector<std::size_t> ids;
      for (std::size_t f = ba; f < bb; ++f)
        if (!acc[f - a].poses.empty()) ids.push_back(f);
      std::vector<CellInput> batch(ids.size());
      std::atomic<std::size_t> imputed{0};
      ParallelFor(ids.size(), options.threads, 16, [&](std::size_t k, int) {
        const std::size_t f = ids[k];
        CellAccum& c = acc[f - a];
        const int M = static_cast<int>(c.poses.size()), D = set.dims(f), N = set.texels(f);
        CellInput& in = batch[k];
        in.cell_id = static_cast<std::uint32_t>(f);
        in.poses = std::move(c.poses);
        in.texels = N;
        in.X.resize(M, D);
        std::vector<std::uint8_t> missing;
        if (c.any_missing) missing.assign(static_cast<std::size_t>(M) * D, 0);
        for (int r = 0; r < M; ++r)
          for (int d = 0; d < D; ++d) {
            const std::uint16_t v = c.data[static_cast<std::size_t>(r) * D + d];
            if (v == kMissing) {
              missing[static_cast<std::size_t>(r) * D + d] = 1;
              in.X(r, d) = 0;
            } else {
              in.X(r, d) = static_cast<float>(v) / kFixedScale;
            }
          }
        std::vector<std::uint16_t>().swap(c.data);
        if (c.any_missing) imputed += ImputeMissing(in.X, missing, N, options.impute_iters, impute);
      });
      for (const CellInput& in : batch) {
        stats.cells += 1;
        stats.rows += in.X.rows();
        stats.values += static_cast<std::size_t>(in.X.rows()) * in.X.cols();
        side_sum += set.side(in.cell_id);
      }
      stats.texels_imputed += imputed;
      stats.seconds_impute += Since(t_imp);
      sink(batch);
    }
  }
  if (stats.cells > 0) stats.avg_side = side_sum / static_cast<double>(stats.cells);
}

}  // namespace

void BuildCells(const TriMesh& mesh, const RayCaster& caster, std::span<const CellFrame> frames,
                const FrameLoader& load, const std::vector<int>& sides, const CellOptions& options,
                const EigenOptions& impute, const CellSink& sink, CellBuildStats& stats) {
  ThrowIfError(options.Check());
  const std::size_t F = mesh.faces.size();
  if (sides.size() != F) throw Error("BuildCells: one side per face expected");
  const TriangleSizes sizes = MeasureTriangles(mesh, frames);
  stats = CellBuildStats{};
  stats.triangles = F;
  for (float e : sizes.max_edge_px) stats.max_edge_px = std::max<double>(stats.max_edge_px, e);
  for (int s : sides) stats.fixed_side = std::max(stats.fixed_side, s);
  auto layout_of = [&](std::size_t f) { return CellLayout{sides[f], options.chroma}; };
  CellSet set;
  set.count = F;
  set.dims = [&](std::size_t f) { return layout_of(f).dims(); };
  set.texels = [&](std::size_t f) { return layout_of(f).texels(); };
  set.side = [&](std::size_t f) { return sides[f]; };
  set.facing = [&](std::size_t f) { return static_cast<std::size_t>(sizes.facing[f]); };
  set.warp = [&](std::size_t f, const CellFrame& frame, const RgbImage& image, const std::vector<float>* coverage,
                 std::vector<float>& row, std::vector<std::uint8_t>& known) {
    return WarpTriangle(mesh, caster, static_cast<int>(f), layout_of(f), frame, image, row, known, coverage);
  };
  BuildCellSet(set, caster, frames, load, options, impute, sink, stats);
}

void BuildChartCells(const TriMesh& mesh, const RayCaster& caster, std::span<const CellFrame> frames,
                     const FrameLoader& load, const ChartAtlas& atlas, const CellOptions& options,
                     const EigenOptions& impute, const CellSink& sink, CellBuildStats& stats) {
  ThrowIfError(options.Check());
  const TriangleSizes sizes = MeasureTriangles(mesh, frames);
  stats = CellBuildStats{};
  stats.triangles = mesh.faces.size();
  for (float e : sizes.max_edge_px) stats.max_edge_px = std::max<double>(stats.max_edge_px, e);
  std::vector<std::size_t> facing(atlas.charts.size(), 0);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    if (atlas.chart_of_face[f] >= 0) facing[atlas.chart_of_face[f]] += sizes.facing[f];
  for (std::size_t& n : facing) n = std::min(n, frames.size());
  for (const Chart& c : atlas.charts) stats.fixed_side = std::max(stats.fixed_side, std::max(c.w, c.hgt));
  CellSet set;
  set.count = atlas.charts.size();
  set.dims = [&](std::size_t c) { return atlas.charts[c].dims(); };
  set.texels = [&](std::size_t c) { return static_cast<int>(atlas.charts[c].texels.size()); };
  set.side = [&](std::size_t c) { return std::max(atlas.charts[c].w, atlas.charts[c].hgt); };
  set.facing = [&](std::size_t c) { return facing[c]; };
  set.warp = [&](std::size_t c, const CellFrame& frame, const RgbImage& image, const std::vector<float>* coverage,
                 std::vector<float>& row, std::vector<std::uint8_t>& known) {
    return WarpChart(mesh, caster, atlas.charts[c], frame, image, row, known, coverage);
  };
  BuildCellSet(set, caster, frames, load, options, impute, sink, stats);
}

}  // namespace er
