// Naive surface nets (Gibson 1998): one vertex per grid cell the surface crosses, one quad per
// grid edge it crosses. Written here (about 100 lines) rather than pulling in OpenVDB or CGAL
// for the one generated object; its output is closed whenever the field's zero set lies inside
// the grid.
#include "hal/sim/scene_polygonise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <thread>
#include <vector>

namespace er::hal::sim {

namespace {

// Value and gradient from four samples on a tetrahedron around p (4 field calls, not 7).
float ValueAndGradient(const Field& field, const Eigen::Vector3f& p, float h, Eigen::Vector3f& grad) {
  static const Eigen::Vector3f kTet[4] = {{1, -1, -1}, {-1, -1, 1}, {-1, 1, -1}, {1, 1, 1}};
  float sum = 0;
  grad.setZero();
  for (const auto& k : kTet) {
    const float v = field(p + h * k);
    sum += v;
    grad += v * k;
  }
  grad /= 4 * h;
  return sum / 4;
}

}  // namespace

Eigen::Vector3f FieldNormal(const Field& field, const Eigen::Vector3f& p, float h) {
  Eigen::Vector3f g;
  ValueAndGradient(field, p, h, g);
  const float n = g.norm();
  return n > 0 ? Eigen::Vector3f(g / n) : Eigen::Vector3f::UnitZ();
}

TriMesh Polygonise(const Field& field, const PolygoniseOptions& opt) {
  const float h = opt.cell;
  const Eigen::Vector3f o = opt.min_corner;
  const Eigen::Vector3f ext = opt.max_corner - opt.min_corner;
  const int nx = std::max(2, static_cast<int>(std::ceil(ext.x() / h)));
  const int ny = std::max(2, static_cast<int>(std::ceil(ext.y() / h)));
  const int nz = std::max(2, static_cast<int>(std::ceil(ext.z() / h)));
  // Nodes (nx+1)(ny+1)(nz+1); cells nx*ny*nz.
  auto node = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(k) * (ny + 1) + j) * (nx + 1) + i;
  };
  auto cell = [&](int i, int j, int k) { return (static_cast<std::size_t>(k) * ny + j) * nx + i; };
  auto pos = [&](int i, int j, int k) { return Eigen::Vector3f(o.x() + i * h, o.y() + j * h, o.z() + k * h); };

  // The field at every node, in blocks of kBlock^3 cells: a block whose centre is much farther
  // from the surface than the block is wide takes the centre's value (same sign everywhere),
  // which skips most of the grid. Needs a field that changes at most about as fast as a distance.
  constexpr int kBlock = 4;
  const float block_reach = 2.0f * kBlock * h * std::sqrt(3.0f);
  std::vector<float> f(static_cast<std::size_t>(nx + 1) * (ny + 1) * (nz + 1));
  {
    const int threads = 2;
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (int bk = t * kBlock; bk <= nz; bk += threads * kBlock)
          for (int bj = 0; bj <= ny; bj += kBlock)
            for (int bi = 0; bi <= nx; bi += kBlock) {
              const int ek = std::min(bk + kBlock, nz + 1), ej = std::min(bj + kBlock, ny + 1),
                        ei = std::min(bi + kBlock, nx + 1);
              const float centre = field(pos(bi, bj, bk) + Eigen::Vector3f::Constant(0.5f * kBlock * h));
              const bool far = std::fabs(centre) > block_reach;
              for (int k = bk; k < ek; ++k)
                for (int j = bj; j < ej; ++j)
                  for (int i = bi; i < ei; ++i) f[node(i, j, k)] = far ? centre : field(pos(i, j, k));
            }
      });
    for (auto& th : pool) th.join();
  }

  static const std::array<std::array<int, 3>, 8> kCorner = {
      {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}};
  static const std::array<std::array<int, 2>, 12> kEdge = {{{0, 1}, {2, 3}, {4, 5}, {6, 7},
                                                            {0, 2}, {1, 3}, {4, 6}, {5, 7},
                                                            {0, 4}, {1, 5}, {2, 6}, {3, 7}}};
  TriMesh mesh;
  std::vector<int> cell_vertex(static_cast<std::size_t>(nx) * ny * nz, -1);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        std::array<float, 8> v;
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          v[c] = f[node(i + kCorner[c][0], j + kCorner[c][1], k + kCorner[c][2])];
          inside += v[c] < 0;
        }
        if (inside == 0 || inside == 8) continue;
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        int n = 0;
        for (const auto& e : kEdge) {
          const float a = v[e[0]], b = v[e[1]];
          if ((a < 0) == (b < 0)) continue;
          const float s = a / (a - b);
          Eigen::Vector3f pa(kCorner[e[0]][0], kCorner[e[0]][1], kCorner[e[0]][2]);
          Eigen::Vector3f pb(kCorner[e[1]][0], kCorner[e[1]][1], kCorner[e[1]][2]);
          sum += pa + s * (pb - pa);
          ++n;
        }
        cell_vertex[cell(i, j, k)] = static_cast<int>(mesh.vertices.size());
        mesh.vertices.push_back(pos(i, j, k) + (sum / static_cast<float>(n)) * h);
      }

  auto quad = [&](std::size_t a, std::size_t b, std::size_t c, std::size_t d, bool flip) {
    std::array<int, 4> q = {cell_vertex[a], cell_vertex[b], cell_vertex[c], cell_vertex[d]};
    if (flip) std::swap(q[1], q[3]);
    // Split along the shorter diagonal: better-shaped triangles.
    const auto& p = mesh.vertices;
    if ((p[q[0]] - p[q[2]]).squaredNorm() <= (p[q[1]] - p[q[3]]).squaredNorm()) {
      mesh.faces.emplace_back(q[0], q[1], q[2]);
      mesh.faces.emplace_back(q[0], q[2], q[3]);
    } else {
      mesh.faces.emplace_back(q[0], q[1], q[3]);
      mesh.faces.emplace_back(q[1], q[2], q[3]);
    }
  };
  // An edge from node (i,j,k) along axis a with a sign change gets the quad of the four cells
  // around it, ordered counter-clockwise about +a; flipped when the outside is at the low end.
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const float f0 = f[node(i, j, k)];
        if (i < nx && j > 0 && k > 0 && j < ny && k < nz) {
          const float f1 = f[node(i + 1, j, k)];
          if ((f0 < 0) != (f1 < 0))
            quad(cell(i, j - 1, k - 1), cell(i, j, k - 1), cell(i, j, k), cell(i, j - 1, k), f0 >= 0);
        }
        if (j < ny && i > 0 && k > 0 && i < nx && k < nz) {
          const float f1 = f[node(i, j + 1, k)];
          if ((f0 < 0) != (f1 < 0))
            quad(cell(i - 1, j, k - 1), cell(i - 1, j, k), cell(i, j, k), cell(i, j, k - 1), f0 >= 0);
        }
        if (k < nz && i > 0 && j > 0 && i < nx && j < ny) {
          const float f1 = f[node(i, j, k + 1)];
          if ((f0 < 0) != (f1 < 0))
            quad(cell(i - 1, j - 1, k), cell(i, j - 1, k), cell(i, j, k), cell(i - 1, j, k), f0 >= 0);
        }
      }

  // Pull every vertex onto the zero set (the field is close to a distance, so a Newton step
  // along the gradient lands near it); never move more than a cell.
  mesh.normals.resize(mesh.vertices.size());
  const float gh = 0.25f * h;
  auto project = [&](std::size_t first, std::size_t step) {
    for (std::size_t vi = first; vi < mesh.vertices.size(); vi += step) {
      Eigen::Vector3f p = mesh.vertices[vi];
      const Eigen::Vector3f start = p;
      Eigen::Vector3f g;
      for (int s = 0; s < opt.projection_steps; ++s) {
        const float v = ValueAndGradient(field, p, gh, g);
        const float g2 = g.squaredNorm();
        if (g2 > 0) p -= (v / g2) * g;
      }
      if ((p - start).norm() > h) p = start;
      mesh.vertices[vi] = p;
      mesh.normals[vi] = FieldNormal(field, p, gh);
    }
  };
  std::thread helper(project, 1, 2);
  project(0, 2);
  helper.join();
  return mesh;
}

}  // namespace er::hal::sim
