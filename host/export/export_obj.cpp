// --format obj: OUT/mesh.obj (millimetres), OUT/mesh.mtl and OUT/texture.png (the texture baked
// at the export's angle). Vertices are shared (v, vn); texture coordinates are per corner (vt),
// OBJ's v up from the image's bottom edge.
#include <cstdio>

#include "common/atomic_file.h"
#include "common/image_io.h"
#include "host/export/export_formats.h"
#include "host/export/mesh_corners.h"

namespace er {
namespace {

void Line(std::string& s, const char* fmt, double a, double b, double c) {
  char buf[128];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  s += buf;
}

}  // namespace

nlohmann::json WriteObjExport(const ExportInputs& in, const std::string& out) {
  const TriMesh& m = in.mesh;
  const TriangleAtlas& atlas = in.texture->atlas;
  std::string obj = "# EigenRig etex export: millimetres, texture at table angle " +
                    std::to_string(in.texture_angle_deg) + " deg\nmtllib mesh.mtl\n";
  obj.reserve(m.vertices.size() * 80 + m.faces.size() * 100);
  const double mm = kMillimetresPerWorldUnit;
  for (const Eigen::Vector3f& v : m.vertices) Line(obj, "v %.6f %.6f %.6f\n", v.x() * mm, v.y() * mm, v.z() * mm);
  const bool normals = !m.normals.empty();
  if (normals)
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
      const Eigen::Vector3f n = m.normals[v].norm() > 1e-6f ? Eigen::Vector3f(m.normals[v].normalized())
                                                           : Eigen::Vector3f(0, 0, 1);
      Line(obj, "vn %.6f %.6f %.6f\n", n.x(), n.y(), n.z());
    }
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2f uv = atlas.Uv(f, k);
      char buf[64];
      std::snprintf(buf, sizeof buf, "vt %.7f %.7f\n", uv.x(), 1.0 - uv.y());
      obj += buf;
    }
  obj += "usemtl baked\n";
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    obj += "f";
    for (int k = 0; k < 3; ++k) {
      const std::string v = std::to_string(m.faces[f][k] + 1), t = std::to_string(3 * f + k + 1);
      obj += " " + v + "/" + t + (normals ? "/" + v : "");
    }
    obj += "\n";
  }
  const std::string mtl = "newmtl baked\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd texture.png\n";
  ThrowIfError(WriteFileAtomic(out + "/mesh.obj", obj));
  ThrowIfError(WriteFileAtomic(out + "/mesh.mtl", mtl));
  ThrowIfError(WritePng(out + "/texture.png", in.texture->image));
  return {{"file", out + "/mesh.obj"}, {"vertices", m.vertices.size()}, {"triangles", m.faces.size()},
          {"unit", "mm"}, {"texture", out + "/texture.png"}};
}

}  // namespace er
