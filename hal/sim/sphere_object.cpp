#include "hal/sim/sphere_object.h"

#include <cmath>
#include <map>
#include <utility>

#include <Eigen/Geometry>

namespace er::hal::sim {
namespace {

// The icosahedron's 12 unit vertices and 20 faces.
void Icosahedron(std::vector<Eigen::Vector3d>& v, std::vector<Eigen::Vector3i>& f) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
       {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (Eigen::Vector3d& p : v) p.normalize();
  f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
       {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
       {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
}

// Splits every triangle into four, the new vertices pushed out onto the unit sphere.
void Subdivide(std::vector<Eigen::Vector3d>& v, std::vector<Eigen::Vector3i>& f) {
  std::map<std::pair<int, int>, int> mid;
  auto midpoint = [&](int a, int b) {
    const std::pair<int, int> key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    v.push_back((v[a] + v[b]).normalized());
    return mid[key] = static_cast<int>(v.size()) - 1;
  };
  std::vector<Eigen::Vector3i> out;
  out.reserve(4 * f.size());
  for (const Eigen::Vector3i& t : f) {
    const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
    out.push_back({t[0], ab, ca});
    out.push_back({t[1], bc, ab});
    out.push_back({t[2], ca, bc});
    out.push_back({ab, bc, ca});
  }
  f = std::move(out);
}

}  // namespace

TriMesh MakeSphereMesh(double diameter_m, const Eigen::Vector2d& centre_xy, double max_edge_m) {
  const double r = diameter_m / 2.0;
  std::vector<Eigen::Vector3d> unit;
  std::vector<Eigen::Vector3i> faces;
  Icosahedron(unit, faces);
  // The icosahedron's edge is 1.05 r; each subdivision halves it (a little less near its vertices).
  double edge = 1.0515 * r;
  for (int level = 0; level < 9 && edge > max_edge_m; ++level, edge /= 2) Subdivide(unit, faces);
  TriMesh mesh;
  const Eigen::Vector3d centre(centre_xy.x(), centre_xy.y(), r);
  mesh.vertices.reserve(unit.size());
  for (const Eigen::Vector3d& u : unit) {
    mesh.vertices.push_back((centre + r * u).cast<float>());
    mesh.normals.push_back(u.cast<float>());
  }
  // Counter-clockwise seen from outside, whatever order the table above lists them in.
  for (Eigen::Vector3i& t : faces)
    if ((unit[t[1]] - unit[t[0]]).cross(unit[t[2]] - unit[t[0]]).dot(unit[t[0]]) < 0) std::swap(t[1], t[2]);
  mesh.faces = std::move(faces);
  mesh.colours.assign(mesh.vertices.size(), Eigen::Vector3f::Constant(kSphereAlbedo));
  mesh.reflectance.assign(mesh.vertices.size(), Luminance(Eigen::Vector3f::Constant(kSphereAlbedo)));
  return mesh;
}

}  // namespace er::hal::sim
