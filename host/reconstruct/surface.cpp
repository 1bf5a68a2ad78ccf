// Surface from registered scans on Open3D: Poisson, support trim, FillHoles, quadric decimation.
#include "host/reconstruct/surface.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/utility/Logging.h>

#include "common/log.h"
#include "host/reconstruct/mesh_holes.h"
#include "host/reconstruct/o3d_util.h"

namespace er {
namespace {

using Mesh = open3d::geometry::TriangleMesh;

// Keeps the connected piece with most triangles, and the pieces with at least `share` of its
// triangles (Poisson and trimming leave islands; an object part whose joint no scan saw is one
// too). components: how many are kept.
void KeepLargestComponent(Mesh& m, double share, std::size_t* components = nullptr) {
  if (m.triangles_.empty()) return;
  auto [cluster, counts, areas] = m.ClusterConnectedTriangles();
  if (components) *components = counts.size();
  if (counts.size() <= 1) return;
  const std::size_t most = *std::max_element(counts.begin(), counts.end());
  std::vector<bool> keep(counts.size());
  std::size_t kept = 0;
  for (std::size_t c = 0; c < counts.size(); ++c) {
    keep[c] = counts[c] == most || (share > 0.0 && counts[c] >= share * most);
    kept += keep[c] ? 1 : 0;
  }
  if (components) *components = kept;
  std::vector<bool> drop(m.triangles_.size());
  for (std::size_t t = 0; t < drop.size(); ++t) drop[t] = !keep[cluster[t]];
  m.RemoveTrianglesByMask(drop);
  m.RemoveUnreferencedVertices();
}

// Every edge on exactly two faces and every vertex fan a single disc. (Open3D's IsWatertight
// adds an all-pairs self-intersection test, far too slow for a raw Poisson surface.)
bool Closed(const Mesh& m) {
  return !m.triangles_.empty() && m.IsEdgeManifold(false) && m.IsVertexManifold();
}

double SignedVolume(const Mesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles_)
    v += m.vertices_[t(0)].dot(m.vertices_[t(1)].cross(m.vertices_[t(2)])) / 6.0;
  return v;
}

// Adds points with the face normal on faces [first, end) of m, about one per spacing^2 of area
// (a fixed seed, so runs repeat).
void SampleFaces(const TriMesh& m, std::size_t first, double spacing,
                 open3d::geometry::PointCloud& out) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t f = first; f < m.faces.size(); ++f) {
    const Eigen::Vector3d a = m.vertices[m.faces[f](0)].cast<double>();
    const Eigen::Vector3d b = m.vertices[m.faces[f](1)].cast<double>();
    const Eigen::Vector3d c = m.vertices[m.faces[f](2)].cast<double>();
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    if (!(area > 0)) continue;
    const Eigen::Vector3d n = cr.normalized();
    const int k = std::max(1, static_cast<int>(std::lround(area / (spacing * spacing))));
    for (int i = 0; i < k; ++i) {
      double s = u(rng), t = u(rng);
      if (s + t > 1) {
        s = 1 - s;
        t = 1 - t;
      }
      out.points_.push_back(a + s * (b - a) + t * (c - a));
      out.normals_.push_back(n);
    }
  }
}

}  // namespace

Status SurfaceOptions::Check() const {
  if (voxel < 0.0) return {Code::kInvalidArgument, "voxel must be >= 0"};
  if (poisson_depth < 4 || poisson_depth > 12)
    return {Code::kInvalidArgument, "poisson_depth must be in 4..12"};
  if (!(poisson_scale >= 1.0)) return {Code::kInvalidArgument, "poisson_scale must be >= 1"};
  if (trim_distance < 0.0) return {Code::kInvalidArgument, "trim_distance must be >= 0"};
  if (balloon_distance < trim_distance)
    return {Code::kInvalidArgument, "balloon_distance must be >= trim_distance"};
  if (trim_density_quantile < 0.0 || trim_density_quantile >= 1.0)
    return {Code::kInvalidArgument, "trim_density_quantile must be in [0, 1)"};
  if (floor.allFinite() && std::abs(floor.head<3>().norm() - 1.0) > 1e-6)
    return {Code::kInvalidArgument, "floor needs a unit normal"};
  if (floor_band < 0.0) return {Code::kInvalidArgument, "floor_band must be >= 0"};
  if (!(component_share >= 0.0 && component_share <= 1.0))
    return {Code::kInvalidArgument, "component_share must be in [0, 1]"};
  if (triangles < 4) return {Code::kInvalidArgument, "triangles must be >= 4"};
  if (reflectance_neighbours < 1)
    return {Code::kInvalidArgument, "reflectance_neighbours must be >= 1"};
  if (threads < 0) return {Code::kInvalidArgument, "threads must be >= 0"};
  return Status::Ok();
}

ManifoldCheck CheckManifold(const TriMesh& mesh, bool self_intersection) {
  const Mesh m = o3d::ToOpen3D(mesh);
  ManifoldCheck c;
  c.edge_manifold = m.IsEdgeManifold(false);
  c.vertex_manifold = m.IsVertexManifold();
  if (self_intersection) {
    c.self_intersecting = m.IsSelfIntersecting();
    c.watertight = c.edge_manifold && c.vertex_manifold && !c.self_intersecting;
  }
  return c;
}

TriMesh BuildSurface(const std::vector<ScanCloud>& scans, const std::vector<Pose3>& world_from_scan,
                     const SurfaceOptions& o, SurfaceReport* report) {
  ThrowIfError(o.Check());
  if (scans.empty() || scans.size() != world_from_scan.size())
    throw Error("one pose per scan is needed to build a surface");
  const auto t0 = std::chrono::steady_clock::now();
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Warning);
  SurfaceReport rep;

  // Every scan's points in the world frame; reflectance kept alongside.
  open3d::geometry::PointCloud merged;
  std::vector<float> refl;
  bool has_refl = false;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const Eigen::Matrix3d r = world_from_scan[i].linear();
    for (std::size_t k = 0; k < scans[i].points.size(); ++k) {
      merged.points_.push_back(world_from_scan[i] * scans[i].points[k]);
      merged.normals_.push_back(r * scans[i].normals[k]);
    }
    refl.insert(refl.end(), scans[i].reflectance.begin(), scans[i].reflectance.end());
    has_refl = has_refl || scans[i].has_reflectance;
  }
  if (merged.points_.empty()) throw Error("no scan points to build a surface from");
  const open3d::geometry::KDTreeFlann tree(merged);
  auto lap = [&, last = t0](const char* what) mutable {
    const auto now = std::chrono::steady_clock::now();
    Log("reconstruct")->debug("surface: {} {:.2f} s", what,
                              std::chrono::duration<double>(now - last).count());
    last = now;
  };
  lap("merge + tree");
  auto down = o3d::Downsample(merged, o.voxel);
  rep.merged_points = down->points_.size();

  auto [poisson, density] = Mesh::CreateFromPointCloudPoisson(
      *down, o.poisson_depth, 0.0f, static_cast<float>(o.poisson_scale), false,
      o.threads == 0 ? -1 : o.threads);
  if (!poisson || poisson->triangles_.empty()) throw Error("Poisson reconstruction gave no surface");
  rep.poisson_triangles = poisson->triangles_.size();
  const bool has_floor = o.floor.allFinite();
  auto height = [&](const Eigen::Vector3d& x) { return o.floor.head<3>().dot(x) + o.floor(3); };

  // Trim: vertices without scan support, and (optionally) of low Poisson density.
  std::vector<bool> drop(poisson->vertices_.size(), false);
  if (o.trim_distance > 0.0) {
    std::vector<int> idx(1);
    std::vector<double> d2(1);
    std::vector<double> dist(drop.size(), std::numeric_limits<double>::infinity());
    for (std::size_t v = 0; v < drop.size(); ++v)
      if (tree.SearchKNN(poisson->vertices_[v], 1, idx, d2) >= 1) dist[v] = std::sqrt(d2[0]);
    if (has_floor)
      for (std::size_t v = 0; v < drop.size(); ++v)
        if (height(poisson->vertices_[v]) < o.floor_band) dist[v] = 0.0;
    // Unsupported regions (connected vertices beyond trim_distance) go only when they reach
    // beyond balloon_distance somewhere: a balloon, not a gap Poisson bridged.
    std::vector<int> parent(drop.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int v) {
      while (parent[v] != v) v = parent[v] = parent[parent[v]];
      return v;
    };
    for (const auto& t : poisson->triangles_)
      for (int k = 0; k < 3; ++k) {
        const int a = t(k), b = t((k + 1) % 3);
        if (dist[a] > o.trim_distance && dist[b] > o.trim_distance) parent[find(a)] = find(b);
      }
    std::vector<double> reach(drop.size(), 0.0);
    for (std::size_t v = 0; v < drop.size(); ++v)
      if (dist[v] > o.trim_distance) reach[find(v)] = std::max(reach[find(v)], dist[v]);
    for (std::size_t v = 0; v < drop.size(); ++v)
      drop[v] = dist[v] > o.trim_distance && reach[find(v)] > o.balloon_distance;
  }
  if (o.trim_density_quantile > 0.0) {
    std::vector<double> sorted = density;
    auto q = sorted.begin() + static_cast<long>(o.trim_density_quantile * (sorted.size() - 1));
    std::nth_element(sorted.begin(), q, sorted.end());
    for (std::size_t v = 0; v < drop.size(); ++v) drop[v] = drop[v] || density[v] < *q;
  }
  rep.trimmed_vertices = static_cast<std::size_t>(std::count(drop.begin(), drop.end(), true));
  if (has_floor) {
    const Eigen::Vector3d up = o.floor.head<3>();
    for (auto& v : poisson->vertices_)
      if (const double h = height(v); h < 0.0) v -= h * up;
  }

  lap("poisson + trim mask");
  Mesh closed = *poisson;
  KeepLargestComponent(closed, o.component_share);
  Mesh surface = closed;
  if (rep.trimmed_vertices > 0) {
    Mesh trimmed = *poisson;
    trimmed.RemoveVerticesByMask(drop);
    KeepLargestComponent(trimmed, o.component_share);
    TriMesh capped = o3d::FromOpen3D(trimmed);
    const HoleFillReport fill = FillHolesWithFans(capped);
    rep.hole_loops = fill.loops;
    Mesh filled = o3d::ToOpen3D(capped);
    if (o.recap_poisson && fill.closed) {
      // The fans are flat and may cut through the surface near a curved rim: sample them into
      // the cloud and solve Poisson again, so the caps become part of one implicit surface
      // (closed and free of self-intersections by construction).
      open3d::geometry::PointCloud with_caps = *down;
      SampleFaces(capped, fill.first_cap_face, std::max(o.voxel, 0.0005), with_caps);
      auto [again, unused] = Mesh::CreateFromPointCloudPoisson(
          with_caps, o.poisson_depth, 0.0f, static_cast<float>(o.poisson_scale), false,
          o.threads == 0 ? -1 : o.threads);
      if (again && !again->triangles_.empty()) {
        filled = *again;
        KeepLargestComponent(filled, o.component_share);
      }
    }
    if (Closed(filled) || !o.require_closed) {
      surface = std::move(filled);
      rep.trim_kept = true;
    } else {
      Log("reconstruct")->warn("trimmed surface could not be closed; keeping the untrimmed one");
    }
  }

  lap("trim + cap");
  auto dec = surface.SimplifyQuadricDecimation(o.triangles,
                                               std::numeric_limits<double>::infinity(), 1.0);
  dec->RemoveDegenerateTriangles();
  dec->RemoveUnreferencedVertices();
  KeepLargestComponent(*dec, o.component_share, &rep.components);
  if (!Closed(*dec)) {
    // Quadric collapses can leave a non-manifold edge; cut it out and cap the hole it leaves.
    TriMesh t = o3d::FromOpen3D(*dec);
    rep.repaired_loops += FillHolesWithFans(t).loops;
    *dec = o3d::ToOpen3D(t);
    KeepLargestComponent(*dec, o.component_share, &rep.components);
  }
  // Open3D's quadric decimation does not test for fold-overs: cut out the triangles that
  // intersect (with their vertex neighbours) and cap the small holes left (all pairs test).
  for (int round = 0; o.check_self_intersection && round < o.intersection_repairs; ++round) {
    const std::vector<Eigen::Vector2i> pairs = dec->GetSelfIntersectingTriangles();
    if (pairs.empty()) break;
    std::vector<std::uint8_t> bad_vertex(dec->vertices_.size(), 0);
    for (const auto& p : pairs)
      for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 3; ++j) bad_vertex[dec->triangles_[p(k)](j)] = 1;
    std::vector<bool> drop(dec->triangles_.size());
    for (std::size_t f = 0; f < drop.size(); ++f) {
      const auto& t = dec->triangles_[f];
      drop[f] = bad_vertex[t(0)] || bad_vertex[t(1)] || bad_vertex[t(2)];
    }
    dec->RemoveTrianglesByMask(drop);
    dec->RemoveUnreferencedVertices();
    TriMesh t = o3d::FromOpen3D(*dec);
    rep.repaired_loops += FillHolesWithFans(t).loops;
    *dec = o3d::ToOpen3D(t);
    KeepLargestComponent(*dec, o.component_share, &rep.components);
    rep.intersections_repaired += pairs.size();
  }
  if (SignedVolume(*dec) < 0.0) {
    for (auto& t : dec->triangles_) std::swap(t(1), t(2));
  }

  TriMesh out = o3d::FromOpen3D(*dec);
  out.ComputeNormals();
  lap("decimation");
  if (has_refl) {
    out.reflectance.resize(out.vertices.size());
    std::vector<int> idx;
    std::vector<double> d2;
    for (std::size_t v = 0; v < out.vertices.size(); ++v) {
      const int k = tree.SearchKNN(Eigen::Vector3d(out.vertices[v].cast<double>()),
                                   o.reflectance_neighbours, idx, d2);
      double sw = 0.0, s = 0.0;
      for (int j = 0; j < k; ++j) {
        const double w = 1.0 / (std::sqrt(d2[j]) + 1e-6);
        sw += w;
        s += w * refl[idx[j]];
      }
      out.reflectance[v] = sw > 0 ? static_cast<float>(s / sw) : 0.0f;
    }
  }
  lap("attributes");
  const ManifoldCheck mc = CheckManifold(out, o.check_self_intersection);
  lap("checks");
  rep.edge_manifold = mc.edge_manifold;
  rep.vertex_manifold = mc.vertex_manifold;
  rep.watertight = mc.watertight;
  rep.self_intersecting = mc.self_intersecting;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;
  return out;
}

}  // namespace er
