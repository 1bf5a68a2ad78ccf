#include "host/cells/chart_atlas.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <unordered_set>
#include <unordered_map>

#include "common/status.h"
#include "host/cells/cell_builder.h"
#include "host/cells/image_sample.h"

namespace er {

Status ChartOptions::Check() const {
  if (!(texel_px > 0.05 && texel_px <= 8)) return {Code::kInvalidArgument, "texel_px must be in (0.05, 8]"};
  if (!(normal_dot >= 0 && normal_dot < 1)) return {Code::kInvalidArgument, "chart normal_dot must be in [0, 1)"};
  if (max_faces < 1) return {Code::kInvalidArgument, "chart max_faces must be >= 1"};
  if (!(gutter >= 0 && gutter <= 4)) return {Code::kInvalidArgument, "chart gutter must be in [0, 4]"};
  if (!(rim >= 0 && rim <= 4)) return {Code::kInvalidArgument, "chart rim must be in [0, 4]"};
  return Status::Ok();
}

namespace {

// Floor division (blocks of negative grid coordinates).
int FloorDiv2(int a) { return a >= 0 ? a / 2 : -((-a + 1) / 2); }

std::uint64_t Key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Barycentrics (l1, l2) of p in the 2-D triangle (q0, q1, q2), and whether it is inside.
bool Barycentric2(const Eigen::Vector2d q[3], const Eigen::Vector2d& p, double& l1, double& l2) {
  const Eigen::Vector2d e1 = q[1] - q[0], e2 = q[2] - q[0], d = p - q[0];
  const double det = e1.x() * e2.y() - e1.y() * e2.x();
  if (std::abs(det) < 1e-18) return false;
  l1 = (d.x() * e2.y() - d.y() * e2.x()) / det;
  l2 = (e1.x() * d.y() - e1.y() * d.x()) / det;
  return l1 >= -1e-9 && l2 >= -1e-9 && l1 + l2 <= 1 + 1e-9;
}

// Closest point of the 2-D triangle to p: its distance and barycentrics.
double ClosestOnTriangle(const Eigen::Vector2d q[3], const Eigen::Vector2d& p, double& l1, double& l2) {
  double best = 1e300;
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector2d a = q[e], b = q[(e + 1) % 3];
    const double len2 = (b - a).squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(b - a) / len2, 0.0, 1.0) : 0.0;
    const double d = (a + t * (b - a) - p).norm();
    if (d < best) {
      best = d;
      double w[3] = {0, 0, 0};
      w[e] = 1 - t;
      w[(e + 1) % 3] = t;
      l1 = w[1], l2 = w[2];
    }
  }
  return best;
}

// Calls f(a, b, d, l1, l2) for every grid point within `reach` grid units of the 2-D triangle q:
// d its distance (0 inside), (l1, l2) the barycentrics of it or of its closest point.
template <class F>
void ForGridPointsNear(const Eigen::Vector2d q[3], double reach, const F& f) {
  const double lo_a = std::min({q[0].x(), q[1].x(), q[2].x()}) - reach;
  const double hi_a = std::max({q[0].x(), q[1].x(), q[2].x()}) + reach;
  const double lo_b = std::min({q[0].y(), q[1].y(), q[2].y()}) - reach;
  const double hi_b = std::max({q[0].y(), q[1].y(), q[2].y()}) + reach;
  for (int b = static_cast<int>(std::ceil(lo_b)); b <= static_cast<int>(std::floor(hi_b)); ++b)
    for (int a = static_cast<int>(std::ceil(lo_a)); a <= static_cast<int>(std::floor(hi_a)); ++a) {
      const Eigen::Vector2d p(a, b);
      double l1 = 0, l2 = 0, d = 0;
      if (!Barycentric2(q, p, l1, l2)) d = ClosestOnTriangle(q, p, l1, l2);
      if (d <= reach) f(a, b, d, l1, l2);
    }
}

struct Candidate {
  double dist = 1e300;
  ChartTexel texel;
};

// Bilinear (renormalised over the points present) or Catmull-Rom bicubic (all 16 present)
// weights on a dense window of indices; indices >= limit count as absent.
ChartWeights WindowWeights(const std::vector<std::int32_t>& at, int x0, int y0, int w, int h, double u, double v,
                           bool cubic, std::int32_t limit) {
  ChartWeights out;
  const int i0 = static_cast<int>(std::floor(u)), j0 = static_cast<int>(std::floor(v));
  const double fx = u - i0, fy = v - j0;
  auto index = [&](int i, int j) -> std::int32_t {
    const int x = i - x0, y = j - y0;
    if (x < 0 || y < 0 || x >= w || y >= h) return -1;
    const std::int32_t id = at[static_cast<std::size_t>(y) * w + x];
    return id < limit ? id : -1;
  };
  if (cubic) {
    bool all = true;
    for (int j = -1; j <= 2 && all; ++j)
      for (int i = -1; i <= 2 && all; ++i) all = index(i0 + i, j0 + j) >= 0;
    if (all) {
      double wx[4], wy[4];
      for (int q = 0; q < 4; ++q) wx[q] = CatmullRom(fx - (q - 1)), wy[q] = CatmullRom(fy - (q - 1));
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
          out.index[out.count] = index(i0 + i - 1, j0 + j - 1);
          out.weight[out.count] = static_cast<float>(wx[i] * wy[j]);
          ++out.count;
        }
      return out;
    }
  }
  const int di[4] = {0, 1, 0, 1}, dj[4] = {0, 0, 1, 1};
  const double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  double sum = 0;
  for (int c = 0; c < 4; ++c) {
    const std::int32_t id = index(i0 + di[c], j0 + dj[c]);
    if (id < 0 || wt[c] <= 0) continue;
    out.index[out.count] = id;
    out.weight[out.count] = static_cast<float>(wt[c]);
    sum += wt[c];
    ++out.count;
  }
  if (out.count > 0 && sum > 0) {
    for (int c = 0; c < out.count; ++c) out.weight[c] = static_cast<float>(out.weight[c] / sum);
    return out;
  }
  // Outside every square of the window (a point beyond the gutter): the nearest grid point there is.
  out.count = 0;
  double best = 1e300;
  for (int j = j0 - 1; j <= j0 + 2; ++j)
    for (int i = i0 - 1; i <= i0 + 2; ++i) {
      const std::int32_t id = index(i, j);
      const double d = (i - u) * (i - u) + (j - v) * (j - v);
      if (id >= 0 && d < best) best = d, out.index[0] = id, out.weight[0] = 1.0f, out.count = 1;
    }
  return out;
}

}  // namespace

namespace {

constexpr std::int32_t kAll = std::numeric_limits<std::int32_t>::max();

ChartWeights Chroma(const Chart& c, double u, double v, std::int32_t limit) {
  if (c.chroma == ChromaLayout::k444) return WindowWeights(c.block_at, c.ba0, c.bb0, c.bw, c.bh, u, v, false, limit);
  return WindowWeights(c.block_at, c.ba0, c.bb0, c.bw, c.bh, (u - 0.5) * 0.5, (v - 0.5) * 0.5, false, limit);
}

}  // namespace

ChartWeights Chart::LumaWeights(double u, double v) const {
  return WindowWeights(texel_at, a0, b0, w, hgt, u, v, true, kAll);
}

ChartWeights Chart::ChromaWeights(double u, double v) const { return Chroma(*this, u, v, kAll); }

ChartWeights Chart::StoredLumaWeights(double u, double v) const {
  return WindowWeights(texel_at, a0, b0, w, hgt, u, v, true, static_cast<std::int32_t>(texels.size()));
}

ChartWeights Chart::StoredChromaWeights(double u, double v) const { return Chroma(*this, u, v, blocks); }

namespace {

// Edge-adjacent faces of every face, ascending: the hash map's order must not decide the charts.
std::vector<std::vector<std::int32_t>> FaceNeighbours(const TriMesh& mesh) {
  const std::size_t F = mesh.faces.size();
  std::unordered_map<std::uint64_t, std::vector<std::int32_t>> by_edge;
  by_edge.reserve(F * 2);
  for (std::size_t f = 0; f < F; ++f)
    for (int e = 0; e < 3; ++e) {
      const int a = mesh.faces[f][e], b = mesh.faces[f][(e + 1) % 3];
      by_edge[Key(std::min(a, b), std::max(a, b))].push_back(static_cast<std::int32_t>(f));
    }
  std::vector<std::vector<std::int32_t>> adj(F);
  for (const auto& [k, fs] : by_edge)
    for (std::int32_t x : fs)
      for (std::int32_t y : fs)
        if (x != y) adj[x].push_back(y);
  for (auto& a : adj) std::sort(a.begin(), a.end());
  return adj;
}

// The dense windows of a chart's stored texels and rim: texel_at (stored t, then N + r), the chroma
// blocks (stored ones numbered in texel order, then the rim's own) and block_at.
void IndexWindows(Chart& c) {
  const std::int32_t N = static_cast<std::int32_t>(c.texels.size());
  int amin = 1 << 30, amax = -(1 << 30), bmin = 1 << 30, bmax = -(1 << 30);
  auto extend = [&](int a, int b) {
    amin = std::min(amin, a), amax = std::max(amax, a), bmin = std::min(bmin, b), bmax = std::max(bmax, b);
  };
  for (const ChartTexel& t : c.texels) extend(t.a, t.b);
  for (const RimTexel& t : c.rim) extend(t.a, t.b);
  c.a0 = amin, c.b0 = bmin, c.w = amax - amin + 1, c.hgt = bmax - bmin + 1;
  c.texel_at.assign(static_cast<std::size_t>(c.w) * c.hgt, -1);
  auto at = [&](int a, int b) -> std::int32_t& { return c.texel_at[static_cast<std::size_t>(b - c.b0) * c.w + (a - c.a0)]; };
  for (std::int32_t t = 0; t < N; ++t) at(c.texels[t].a, c.texels[t].b) = t;
  for (std::size_t r = 0; r < c.rim.size(); ++r) at(c.rim[r].a, c.rim[r].b) = N + static_cast<std::int32_t>(r);
  // Chroma blocks.
  const bool sub = c.chroma == ChromaLayout::k411;
  auto block_a = [&](int a) { return sub ? FloorDiv2(a) : a; };
  c.ba0 = block_a(c.a0), c.bb0 = block_a(c.b0);
  c.bw = block_a(amax) - c.ba0 + 1, c.bh = block_a(bmax) - c.bb0 + 1;
  c.block_at.assign(static_cast<std::size_t>(c.bw) * c.bh, -1);
  auto block = [&](int a, int b) -> std::int32_t& {
    return c.block_at[static_cast<std::size_t>(block_a(b) - c.bb0) * c.bw + (block_a(a) - c.ba0)];
  };
  c.blocks = 0;
  c.block_of_texel.resize(c.texels.size());
  for (std::int32_t t = 0; t < N; ++t) {
    std::int32_t& blk = block(c.texels[t].a, c.texels[t].b);
    if (blk < 0) blk = c.blocks++;
    c.block_of_texel[t] = blk;
  }
  c.rim_blocks = 0;
  for (RimTexel& t : c.rim) {
    std::int32_t& blk = block(t.a, t.b);
    if (blk < 0) blk = c.blocks + c.rim_blocks++;
    t.block = blk >= c.blocks ? blk - c.blocks : -1;
  }
}

// The texels of a grown chart (members, their plane coordinates in metres, c.h set), its dense
// texel window and its chroma blocks.
void PlaceTexels(Chart& c, const std::vector<std::int32_t>& members,
                 const std::vector<std::array<Eigen::Vector2d, 3>>& uv, const ChartOptions& o) {
  // Texels: grid points within the gutter of a member, on the member that holds them.
  std::unordered_map<std::uint64_t, Candidate> found;
  for (std::size_t m = 0; m < members.size(); ++m) {
    Eigen::Vector2d q[3];
    for (int k = 0; k < 3; ++k) q[k] = uv[m][k] / c.h;
    ForGridPointsNear(q, o.gutter, [&](int a, int b, double d, double l1, double l2) {
      Candidate& slot = found[Key(a, b)];
      if (d < slot.dist) {  // members in order: a tie keeps the first
        slot.dist = d;
        slot.texel = {members[m], static_cast<float>(std::clamp(l1, 0.0, 1.0)),
                      static_cast<float>(std::clamp(l2, 0.0, 1.0)), a, b};
      }
    });
  }
  for (const auto& [k, cand] : found) c.texels.push_back(cand.texel);
  std::sort(c.texels.begin(), c.texels.end(),
            [](const ChartTexel& x, const ChartTexel& y) { return x.b != y.b ? x.b < y.b : x.a < y.a; });
  IndexWindows(c);
}

// 3-D closest point of the triangle (a, b, c) to p (Ericson, Real-Time Collision Detection,
// 5.1.5): a few candidate faces per rim texel do not warrant a scene query.
Eigen::Vector3d ClosestOnTriangle3(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Every chart's rim (ChartOptions::rim): the grid points within `rim` grid units of a member that
// hold no stored texel, each read on the nearest face of a neighbouring chart.
void PlaceRims(ChartAtlas& atlas, const TriMesh& mesh, const ChartOptions& o) {
  if (!(o.rim > 0)) return;
  std::vector<std::vector<std::int32_t>> faces_of_vertex(mesh.vertices.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) faces_of_vertex[mesh.faces[f][k]].push_back(static_cast<std::int32_t>(f));
  auto vertex = [&](std::int32_t f, int k) { return mesh.vertices[mesh.faces[f][k]].cast<double>(); };
  for (std::size_t ci = 0; ci < atlas.charts.size(); ++ci) {
    Chart& c = atlas.charts[ci];
    const std::vector<std::int32_t>& members = c.faces;
    // Faces that share a vertex with a member: the members themselves, and the neighbours.
    std::vector<std::int32_t> near;
    for (std::int32_t m : members)
      for (int k = 0; k < 3; ++k)
        for (std::int32_t g : faces_of_vertex[mesh.faces[m][k]])
          if (atlas.chart_of_face[g] >= 0) near.push_back(g);
    std::sort(near.begin(), near.end());
    near.erase(std::unique(near.begin(), near.end()), near.end());
    auto stored = [&](int a, int b) {
      const int x = a - c.a0, y = b - c.b0;
      return x >= 0 && y >= 0 && x < c.w && y < c.hgt && c.texel_at[static_cast<std::size_t>(y) * c.w + x] >= 0;
    };
    std::unordered_set<std::uint64_t> seen;
    std::vector<std::pair<int, int>> points;
    for (std::int32_t m : members) {
      Eigen::Vector2d q[3];
      for (int k = 0; k < 3; ++k) q[k] = c.Grid(vertex(m, k));
      ForGridPointsNear(q, o.rim, [&](int a, int b, double, double, double) {
        if (!stored(a, b) && seen.insert(Key(a, b)).second) points.emplace_back(b, a);
      });
    }
    std::sort(points.begin(), points.end());
    for (const auto& [b, a] : points) {
      RimTexel t;
      t.a = a, t.b = b;
      const Eigen::Vector3d X = c.origin + c.h * (a * c.t1 + b * c.t2);
      double best = 1e300;
      std::int32_t best_face = -1;
      Eigen::Vector3d best_point = X;
      for (std::int32_t g : near) {
        const Eigen::Vector3d Y = ClosestOnTriangle3(X, vertex(g, 0), vertex(g, 1), vertex(g, 2));
        const double d = (Y - X).squaredNorm();
        if (d < best) best = d, best_face = g, best_point = Y;
      }
      // A member nearest (the surface folds back under the plane) or no neighbour within reach:
      // the chart's own texels.
      if (best_face >= 0 && atlas.chart_of_face[best_face] != static_cast<std::int32_t>(ci) &&
          std::sqrt(best) <= (o.rim + 1) * c.h) {
        t.face = best_face;
        t.point = best_point.cast<float>();
      }
      double nearest = 1e300;
      for (std::size_t i = 0; i < c.texels.size(); ++i) {
        const double d = std::hypot(c.texels[i].a - a, c.texels[i].b - b);
        if (d < nearest) nearest = d, t.nearest = static_cast<std::int32_t>(i);
      }
      c.rim.push_back(t);
    }
    IndexWindows(c);
  }
}
}  // namespace

ChartAtlas BuildChartAtlas(const TriMesh& mesh, std::span<const CellFrame> frames, const ChartOptions& o) {
  ThrowIfError(o.Check());
  const std::size_t F = mesh.faces.size();
  const std::vector<float> ppm = MeasureTriangles(mesh, frames).max_px_per_m;
  std::vector<Eigen::Vector3d> normal(F);
  for (std::size_t f = 0; f < F; ++f) {
    const Eigen::Vector3i& ix = mesh.faces[f];
    const Eigen::Vector3d v0 = mesh.vertices[ix[0]].cast<double>();
    const Eigen::Vector3d n = (mesh.vertices[ix[1]].cast<double>() - v0).cross(mesh.vertices[ix[2]].cast<double>() - v0);
    normal[f] = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
  }
  const std::vector<std::vector<std::int32_t>> adj = FaceNeighbours(mesh);

  ChartAtlas atlas;
  atlas.chart_of_face.assign(F, -1);
  auto vertex = [&](std::int32_t f, int k) { return mesh.vertices[mesh.faces[f][k]].cast<double>(); };
  for (std::size_t seed = 0; seed < F; ++seed) {
    if (atlas.chart_of_face[seed] >= 0 || !(ppm[seed] > 0) || normal[seed].squaredNorm() == 0) continue;
    const std::int32_t id = static_cast<std::int32_t>(atlas.charts.size());
    Chart c;
    c.chroma = o.chroma;
    const Eigen::Vector3d n = normal[seed];
    const Eigen::Vector3d e1 = vertex(static_cast<std::int32_t>(seed), 1) - vertex(static_cast<std::int32_t>(seed), 0);
    c.t1 = (e1 - e1.dot(n) * n).normalized();
    c.t2 = n.cross(c.t1);
    // Grid point (0, 0) on the seed's vertex: every chart, even one smaller than a grid square,
    // holds a texel without a gutter.
    c.origin = vertex(static_cast<std::int32_t>(seed), 0);
    // Grow breadth first over edges; a face whose plane coordinates would land on a member's
    // (the surface folds back under the cone) stays out.
    std::vector<std::int32_t> members{static_cast<std::int32_t>(seed)};
    std::vector<std::array<Eigen::Vector2d, 3>> uv;
    auto plane = [&](std::int32_t f) {
      std::array<Eigen::Vector2d, 3> q;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d d = vertex(f, k) - c.origin;
        q[k] = {d.dot(c.t1), d.dot(c.t2)};
      }
      return q;
    };
    uv.push_back(plane(static_cast<std::int32_t>(seed)));
    atlas.chart_of_face[seed] = id;
    std::deque<std::int32_t> queue{static_cast<std::int32_t>(seed)};
    while (!queue.empty() && static_cast<int>(members.size()) < o.max_faces) {
      const std::int32_t f = queue.front();
      queue.pop_front();
      for (std::int32_t g : adj[f]) {
        if (static_cast<int>(members.size()) >= o.max_faces) break;
        if (atlas.chart_of_face[g] >= 0 || !(ppm[g] > 0) || normal[g].dot(n) < o.normal_dot) continue;
        const auto q = plane(g);
        const Eigen::Vector2d cg = (q[0] + q[1] + q[2]) / 3.0;
        bool overlaps = false;
        for (std::size_t m = 0; m < members.size() && !overlaps; ++m) {
          double l1, l2;
          const Eigen::Vector2d cm = (uv[m][0] + uv[m][1] + uv[m][2]) / 3.0;
          overlaps = Barycentric2(uv[m].data(), cg, l1, l2) || Barycentric2(q.data(), cm, l1, l2);
        }
        if (overlaps) continue;
        atlas.chart_of_face[g] = id;
        members.push_back(g);
        uv.push_back(q);
        queue.push_back(g);
      }
    }
    // A texel step on a member tilted by theta from the plane is h / cos(theta) on its surface.
    double px = 0;
    for (std::int32_t f : members) px = std::max(px, static_cast<double>(ppm[f]) / std::max(0.1, normal[f].dot(n)));
    c.h = o.texel_px / px;

    PlaceTexels(c, members, uv, o);
    c.faces = std::move(members);
    atlas.charts.push_back(std::move(c));
  }
  PlaceRims(atlas, mesh, o);
  return atlas;
}

}  // namespace er
