#ifdef ER_HAVE_EMBREE  // built with the renderer (see hal/CMakeLists.txt)
#include "hal/sim/obj_loader.h"

#include <tiny_obj_loader.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "hal/sim/obj_loader_texture.h"

namespace er::hal::sim {

Status LoadObjObject(const std::string& obj_path, const std::string& texture_path, double scale,
                     LoadedObject& out) {
  tinyobj::ObjReaderConfig cfg;
  cfg.triangulate = true;
  cfg.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(obj_path, cfg))
    return {Code::kNotFound, "object " + obj_path + ": " + reader.Error()};
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const auto& materials = reader.GetMaterials();

  // The texture: the configured PNG, else the first material's map_Kd.
  std::string tex_path = texture_path;
  if (tex_path.empty())
    for (const auto& m : materials)
      if (!m.diffuse_texname.empty()) {
        tex_path = (std::filesystem::path(obj_path).parent_path() / m.diffuse_texname).string();
        break;
      }
  TextureImage image;
  if (!tex_path.empty()) ER_RETURN_IF_ERROR(ReadPngTexture(tex_path, image));

  // Only the vertices faces use, renumbered; positions turned y-up -> z-up and scaled.
  const std::size_t nv = attrib.vertices.size() / 3;
  std::vector<int> remap(nv, -1);
  TriMesh mesh;
  std::vector<Eigen::Vector2f> corner_uvs;
  std::vector<Eigen::Vector3f> face_colours;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float s = static_cast<float>(scale);
  for (const auto& shape : reader.GetShapes()) {
    const auto& m = shape.mesh;
    for (std::size_t f = 0; f < m.num_face_vertices.size(); ++f) {
      if (m.num_face_vertices[f] != 3)
        return {Code::kInvalidArgument, "object " + obj_path + ": a face that is not a triangle"};
      Eigen::Vector3i tri;
      for (int c = 0; c < 3; ++c) {
        const tinyobj::index_t idx = m.indices[3 * f + c];
        if (idx.vertex_index < 0 || static_cast<std::size_t>(idx.vertex_index) >= nv)
          return {Code::kInvalidArgument, "object " + obj_path + ": vertex index out of range"};
        int& v = remap[idx.vertex_index];
        if (v < 0) {
          const float* p = &attrib.vertices[3 * idx.vertex_index];
          v = static_cast<int>(mesh.vertices.size());
          mesh.vertices.emplace_back(s * p[0], -s * p[2], s * p[1]);
        }
        tri[c] = v;
        if (idx.texcoord_index >= 0 && 2 * static_cast<std::size_t>(idx.texcoord_index) + 1 < attrib.texcoords.size())
          corner_uvs.emplace_back(attrib.texcoords[2 * idx.texcoord_index], attrib.texcoords[2 * idx.texcoord_index + 1]);
        else
          corner_uvs.emplace_back(nan, nan);
      }
      mesh.faces.push_back(tri);
      const int mid = f < m.material_ids.size() ? m.material_ids[f] : -1;
      if (mid >= 0 && static_cast<std::size_t>(mid) < materials.size())
        face_colours.emplace_back(materials[mid].diffuse[0], materials[mid].diffuse[1], materials[mid].diffuse[2]);
      else
        face_colours.emplace_back(0.7f, 0.7f, 0.7f);
    }
  }
  if (mesh.faces.empty()) return {Code::kInvalidArgument, "object " + obj_path + ": no faces"};

  // Stand it on the table: centred on the axis, lowest point on z = 0.
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f shift(-0.5f * (lo.x() + hi.x()), -0.5f * (lo.y() + hi.y()), -lo.z());
  for (auto& p : mesh.vertices) p += shift;
  mesh.ComputeNormals();

  auto texture = std::make_unique<ImageTexture>(std::move(image), std::move(corner_uvs), std::move(face_colours));
  // Per-vertex paint: the mean over the vertex's corners (texture seams split a vertex's uvs).
  std::vector<Eigen::Vector3f> sum(mesh.vertices.size(), Eigen::Vector3f::Zero());
  std::vector<int> count(mesh.vertices.size(), 0);
  static const float kBary[3][2] = {{0, 0}, {1, 0}, {0, 1}};
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = mesh.faces[f][c];
      sum[v] += texture->AlbedoAt(static_cast<int>(f), kBary[c][0], kBary[c][1], mesh.vertices[v]);
      ++count[v];
    }
  mesh.colours.resize(mesh.vertices.size());
  mesh.reflectance.resize(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    mesh.colours[v] = sum[v] / static_cast<float>(std::max(1, count[v]));
    mesh.reflectance[v] = Luminance(mesh.colours[v]);
  }
  out.mesh = std::move(mesh);
  out.texture = std::move(texture);
  return Status::Ok();
}

}  // namespace er::hal::sim
#endif  // ER_HAVE_EMBREE
