#include "host/hull/marching_cubes.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>

// The case tables, in an unnamed global namespace there.
#include <open3d/pipelines/integration/MarchingCubesConst.h>

#include "common/status.h"

namespace er {

IsoSurface MarchingCubes(const CarveGrid& g) {
  const int n = g.n;
  if (n < 2 || g.sdf.size() != static_cast<std::size_t>(n) * n * n)
    throw Error("marching cubes: the grid is not n^3 distances");
  auto at = [&](int x, int y, int z) { return g.sdf[(static_cast<std::size_t>(x) * n + y) * n + z]; };
  const double half = 0.5 * g.voxel;
  IsoSurface out;
  // Key of a grid edge: its start corner and axis.
  std::unordered_map<std::uint64_t, int> vertex_of_edge;
  int edge_vertex[12];
  for (int x = 0; x < n - 1; ++x)
    for (int y = 0; y < n - 1; ++y)
      for (int z = 0; z < n - 1; ++z) {
        float f[8];
        int cube = 0;
        for (int i = 0; i < 8; ++i) {
          f[i] = at(x + ::shift[i](0), y + ::shift[i](1), z + ::shift[i](2));
          if (f[i] < 0.0f) cube |= 1 << i;
        }
        if (cube == 0 || cube == 255) continue;
        for (int i = 0; i < 12; ++i) {
          if (!(::edge_table[cube] & (1 << i))) continue;
          const Eigen::Vector4i e = Eigen::Vector4i(x, y, z, 0) + ::edge_shift[i];
          const std::uint64_t key =
              ((static_cast<std::uint64_t>(e(0)) * n + e(1)) * n + e(2)) * 3 + static_cast<std::uint64_t>(e(3));
          auto [it, added] = vertex_of_edge.try_emplace(key, static_cast<int>(out.vertices.size()));
          edge_vertex[i] = it->second;
          if (!added) continue;
          Eigen::Vector3d p(half + g.voxel * e(0), half + g.voxel * e(1), half + g.voxel * e(2));
          const double f0 = std::abs(static_cast<double>(f[::edge_to_vert[i][0]]));
          const double f1 = std::abs(static_cast<double>(f[::edge_to_vert[i][1]]));
          p(e(3)) += f0 * g.voxel / (f0 + f1);
          out.vertices.push_back(p + g.origin);
        }
        for (int i = 0; ::tri_table[cube][i] != -1; i += 3)
          out.triangles.emplace_back(edge_vertex[::tri_table[cube][i]], edge_vertex[::tri_table[cube][i + 2]],
                                     edge_vertex[::tri_table[cube][i + 1]]);
      }
  return out;
}

}  // namespace er
