#include "host/reconstruct/mesh_holes.h"

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace er {
namespace {

std::uint64_t Key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

// Directed edge -> number of faces using it in that direction, and undirected counts.
struct EdgeMaps {
  std::unordered_map<std::uint64_t, int> directed;
  std::unordered_map<std::uint64_t, int> undirected;
};

EdgeMaps BuildEdges(const TriMesh& m) {
  EdgeMaps e;
  e.directed.reserve(m.faces.size() * 3);
  e.undirected.reserve(m.faces.size() * 3);
  for (const auto& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f(k), b = f((k + 1) % 3);
      ++e.directed[Key(a, b)];
      ++e.undirected[Key(std::min(a, b), std::max(a, b))];
    }
  }
  return e;
}

void DropUnreferenced(TriMesh& m) {
  std::vector<int> remap(m.vertices.size(), -1);
  std::vector<Eigen::Vector3f> v;
  for (auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      int& r = remap[f(k)];
      if (r < 0) {
        r = static_cast<int>(v.size());
        v.push_back(m.vertices[f(k)]);
      }
      f(k) = r;
    }
  m.vertices = std::move(v);
}

}  // namespace

EdgeCounts CountEdges(const TriMesh& mesh) {
  EdgeCounts c;
  for (const auto& [k, n] : BuildEdges(mesh).undirected) {
    if (n == 1) ++c.boundary;
    if (n > 2) ++c.non_manifold;
  }
  return c;
}

HoleFillReport FillHolesWithFans(TriMesh& m) {
  HoleFillReport rep;
  m.normals.clear();
  m.reflectance.clear();
  m.colours.clear();
  m.uvs.clear();
  // Make the boundary simple: a boundary vertex must have exactly one outgoing boundary edge;
  // faces at vertices that have more, and faces with two or three boundary edges, go.
  for (int pass = 0; pass < 50; ++pass) {
    const EdgeMaps e = BuildEdges(m);
    std::vector<int> out_boundary(m.vertices.size(), 0);
    std::vector<std::uint8_t> bad_vertex(m.vertices.size(), 0);
    for (const auto& f : m.faces)
      for (int k = 0; k < 3; ++k) {
        const int a = f(k), b = f((k + 1) % 3);
        const int n = e.undirected.at(Key(std::min(a, b), std::max(a, b)));
        if (n == 1) ++out_boundary[a];
        if (n > 2 || e.directed.at(Key(a, b)) > 1) bad_vertex[a] = bad_vertex[b] = 1;
      }
    for (std::size_t v = 0; v < out_boundary.size(); ++v)
      if (out_boundary[v] > 1) bad_vertex[v] = 1;
    std::vector<Eigen::Vector3i> keep;
    keep.reserve(m.faces.size());
    for (const auto& f : m.faces) {
      int boundary_edges = 0;
      for (int k = 0; k < 3; ++k) {
        const int a = f(k), b = f((k + 1) % 3);
        boundary_edges += e.undirected.at(Key(std::min(a, b), std::max(a, b))) == 1;
      }
      if (bad_vertex[f(0)] || bad_vertex[f(1)] || bad_vertex[f(2)] || boundary_edges >= 2)
        continue;
      keep.push_back(f);
    }
    if (keep.size() == m.faces.size()) break;
    rep.removed_triangles += m.faces.size() - keep.size();
    m.faces = std::move(keep);
  }
  DropUnreferenced(m);

  // Walk the loops: a boundary edge a->b of a face is crossed by the hole as b->a, so the cap
  // triangle (b, a, centre) has the surface's orientation.
  rep.first_cap_face = m.faces.size();
  const EdgeMaps e = BuildEdges(m);
  std::unordered_map<int, int> next;  // along the face direction: a -> b
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f(k), b = f((k + 1) % 3);
      if (e.undirected.at(Key(std::min(a, b), std::max(a, b))) == 1) next[a] = b;
    }
  std::unordered_map<int, bool> seen;
  for (const auto& [start, unused] : next) {
    if (seen[start]) continue;
    std::vector<int> loop;
    int v = start;
    while (!seen[v]) {
      seen[v] = true;
      loop.push_back(v);
      auto it = next.find(v);
      if (it == next.end()) break;
      v = it->second;
    }
    if (loop.size() < 3 || v != start) continue;  // not a closed loop: leave it
    ++rep.loops;
    if (loop.size() == 3) {
      m.faces.emplace_back(loop[1], loop[0], loop[2]);
      continue;
    }
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (int u : loop) c += m.vertices[u];
    c /= static_cast<float>(loop.size());
    const int ci = static_cast<int>(m.vertices.size());
    m.vertices.push_back(c);
    for (std::size_t k = 0; k < loop.size(); ++k)
      m.faces.emplace_back(loop[(k + 1) % loop.size()], loop[k], ci);
  }
  const EdgeCounts c = CountEdges(m);
  rep.closed = !m.faces.empty() && c.boundary == 0 && c.non_manifold == 0;
  return rep;
}

}  // namespace er
