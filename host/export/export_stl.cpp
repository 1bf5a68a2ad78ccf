// --format stl: OUT/mesh.stl, binary STL in millimetres (slicers take STL as millimetres).
#include <cstring>

#include <Eigen/Geometry>

#include "common/atomic_file.h"
#include "host/export/export_formats.h"
#include "host/export/mesh_corners.h"

namespace er {
namespace {

void PutFloats(std::vector<std::uint8_t>& b, const Eigen::Vector3f& v) {
  const std::size_t at = b.size();
  b.resize(at + 12);
  std::memcpy(b.data() + at, v.data(), 12);  // little-endian hosts only, as every PLY writer here
}

}  // namespace

nlohmann::json WriteStlExport(const ExportInputs& in, const std::string& out) {
  const TriMesh& m = in.mesh;
  std::vector<std::uint8_t> b(80, 0);
  const char header[] = "EigenRig etex export: millimetres";
  std::memcpy(b.data(), header, sizeof header - 1);
  const std::uint32_t n = static_cast<std::uint32_t>(m.faces.size());
  b.resize(84);
  std::memcpy(b.data() + 80, &n, 4);
  const float mm = static_cast<float>(kMillimetresPerWorldUnit);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const Eigen::Vector3i& F = m.faces[f];
    const Eigen::Vector3f e = (m.vertices[F[1]] - m.vertices[F[0]]).cross(m.vertices[F[2]] - m.vertices[F[0]]);
    PutFloats(b, e.norm() > 0 ? Eigen::Vector3f(e.normalized()) : Eigen::Vector3f::Zero());
    for (int k = 0; k < 3; ++k) PutFloats(b, m.vertices[F[k]] * mm);
    b.push_back(0);
    b.push_back(0);
  }
  const std::string path = out + "/mesh.stl";
  ThrowIfError(WriteFileAtomic(path, b));
  return {{"file", path}, {"triangles", n}, {"unit", "mm"}};
}

}  // namespace er
