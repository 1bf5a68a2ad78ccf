#include "common/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <climits>
#include <cmath>

#include "common/atomic_file.h"
#include "common/ply_format.h"

namespace er {
namespace {

bool Finite(const Eigen::Vector3f& v) { return v.allFinite(); }
bool Finite(const Eigen::Vector2f& v) { return v.allFinite(); }
bool Finite(float v) { return std::isfinite(v); }

// "normals has 3 entries for 4 vertices" or "normals[2] is not finite".
template <typename T>
std::string CheckAttribute(const std::vector<T>& values, std::size_t vertex_count,
                           const char* what) {
  if (!values.empty() && values.size() != vertex_count) {
    return std::string(what) + " has " + std::to_string(values.size()) + " entries for " +
           std::to_string(vertex_count) + " vertices";
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!Finite(values[i])) return std::string(what) + "[" + std::to_string(i) + "] is not finite";
  }
  return {};
}

std::uint8_t ToByte(float c) {
  const float v = std::clamp(std::isfinite(c) ? c : 0.0f, 0.0f, 1.0f);
  return static_cast<std::uint8_t>(std::lround(v * 255.0f));
}

// Property indices of the vertex attributes we know, -1 where absent.
struct VertexLayout {
  int x = -1, y = -1, z = -1;
  int nx = -1, ny = -1, nz = -1;
  int refl = -1;
  int r = -1, g = -1, b = -1;
  int u = -1, v = -1;
  double colour_scale = 1.0;

  explicit VertexLayout(const ply::Element& e) {
    x = e.Find({"x"});
    y = e.Find({"y"});
    z = e.Find({"z"});
    nx = e.Find({"nx"});
    ny = e.Find({"ny"});
    nz = e.Find({"nz"});
    refl = e.Find({"reflectance", "intensity"});  // "confidence" is the scanner's, not ours
    r = e.Find({"red"});
    g = e.Find({"green"});
    b = e.Find({"blue"});
    u = e.Find({"s", "u", "texture_u", "texture_s"});
    v = e.Find({"t", "v", "texture_v", "texture_t"});
    if (r >= 0) colour_scale = ply::UnitScale(e.properties[r].type);
    // A list under an attribute's name is not that attribute.
    for (int* i : {&x, &y, &z, &nx, &ny, &nz, &refl, &r, &g, &b, &u, &v}) {
      if (*i >= 0 && e.properties[*i].is_list) *i = -1;
    }
  }
  bool normals() const { return nx >= 0 && ny >= 0 && nz >= 0; }
  bool colours() const { return r >= 0 && g >= 0 && b >= 0; }
  bool uvs() const { return u >= 0 && v >= 0; }
};

Status ReadVertices(ply::BodyReader& body, const ply::Element& e, const std::string& path,
                    TriMesh& m) {
  const VertexLayout L(e);
  if (L.x < 0 || L.y < 0 || L.z < 0) {
    return Status(Code::kDataLoss, path + ": element vertex has no x y z properties");
  }
  const std::size_t n = e.count;  // ParseHeader checked it against the file size
  m.vertices.reserve(n);
  if (L.normals()) m.normals.reserve(n);
  if (L.refl >= 0) m.reflectance.reserve(n);
  if (L.colours()) m.colours.reserve(n);
  if (L.uvs()) m.uvs.reserve(n);
  std::vector<double> s(e.properties.size());
  for (std::size_t i = 0; i < n; ++i) {
    ER_RETURN_IF_ERROR(body.Read(e, i, s.data(), -1, nullptr));
    auto f = [&](int k) { return static_cast<float>(s[k]); };
    m.vertices.emplace_back(f(L.x), f(L.y), f(L.z));
    if (L.normals()) m.normals.emplace_back(f(L.nx), f(L.ny), f(L.nz));
    if (L.refl >= 0) m.reflectance.push_back(f(L.refl));
    if (L.colours()) {
      const double k = 1.0 / L.colour_scale;
      m.colours.emplace_back(static_cast<float>(s[L.r] * k), static_cast<float>(s[L.g] * k),
                             static_cast<float>(s[L.b] * k));
    }
    if (L.uvs()) m.uvs.emplace_back(f(L.u), f(L.v));
  }
  return Status::Ok();
}

Status ReadFaces(ply::BodyReader& body, const ply::Element& e, std::uint64_t vertex_count,
                 const std::string& path, TriMesh& m) {
  const int list = e.Find({"vertex_indices", "vertex_index"});
  if (list < 0 || !e.properties[list].is_list) {
    return Status(Code::kDataLoss, path + ": element face has no vertex_indices list");
  }
  m.faces.reserve(e.count);
  std::vector<double> s(e.properties.size());
  std::vector<double> idx;
  for (std::uint64_t i = 0; i < e.count; ++i) {
    ER_RETURN_IF_ERROR(body.Read(e, i, s.data(), list, &idx));
    if (idx.size() < 3) {
      return Status(Code::kDataLoss,
                    body.Where(e, i) + ": face has " + std::to_string(idx.size()) + " vertices");
    }
    for (double v : idx) {
      if (!(v >= 0 && v < static_cast<double>(vertex_count))) {
        return Status(Code::kDataLoss, body.Where(e, i) + ": vertex index " +
                                           std::to_string(static_cast<long long>(v)) +
                                           " out of range (" + std::to_string(vertex_count) +
                                           " vertices)");
      }
    }
    // Polygons become triangle fans; the winding is kept.
    for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
      m.faces.emplace_back(static_cast<int>(idx[0]), static_cast<int>(idx[k]),
                           static_cast<int>(idx[k + 1]));
    }
  }
  return Status::Ok();
}

}  // namespace

void TriMesh::ComputeNormals() {
  // The unnormalised cross product is twice the face area times its normal, so summing it is
  // the area weighting. A vertex on no (non-degenerate) face keeps a zero normal.
  normals.assign(vertices.size(), Eigen::Vector3f::Zero());
  const int n = static_cast<int>(vertices.size());
  for (const Eigen::Vector3i& f : faces) {
    if ((f.array() < 0).any() || (f.array() >= n).any()) continue;  // Validate reports these
    const Eigen::Vector3f c =
        (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
    for (int k = 0; k < 3; ++k) normals[f[k]] += c;
  }
  for (Eigen::Vector3f& v : normals) {
    const float len = v.norm();
    v = len > 0 && std::isfinite(len) ? Eigen::Vector3f(v / len) : Eigen::Vector3f::Zero();
  }
}

Status TriMesh::Validate(const std::string& name) const {
  auto bad = [&](const std::string& what) {
    return Status(Code::kInvalidArgument, "mesh " + name + ": " + what);
  };
  if (vertices.size() > static_cast<std::size_t>(INT_MAX)) return bad("too many vertices");
  const std::size_t count = vertices.size();
  for (const std::string& e :
       {CheckAttribute(vertices, count, "vertices"), CheckAttribute(normals, count, "normals"),
        CheckAttribute(reflectance, count, "reflectance"),
        CheckAttribute(colours, count, "colours"), CheckAttribute(uvs, count, "uvs")}) {
    if (!e.empty()) return bad(e);
  }
  const long long n = static_cast<long long>(vertices.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (faces[i][k] < 0 || faces[i][k] >= n) {
        return bad("face " + std::to_string(i) + " has vertex index " +
                   std::to_string(faces[i][k]) + " out of range (" + std::to_string(n) +
                   " vertices)");
      }
    }
  }
  return Status::Ok();
}

std::vector<std::uint8_t> MeshPlyBytes(const TriMesh& m) {
  // An attribute array of the wrong size is left out rather than read past its end;
  // WriteMeshPly refuses such a mesh through Validate.
  const std::size_t n = m.vertices.size();
  const bool normals = !m.normals.empty() && m.normals.size() == n;
  const bool refl = !m.reflectance.empty() && m.reflectance.size() == n;
  const bool colours = !m.colours.empty() && m.colours.size() == n;
  const bool uvs = !m.uvs.empty() && m.uvs.size() == n;

  std::string h = "ply\nformat binary_little_endian 1.0\ncomment EigenRig mesh\n";
  h += "element vertex " + std::to_string(n) + "\n";
  h += "property float x\nproperty float y\nproperty float z\n";
  if (normals) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (refl) h += "property float reflectance\n";
  if (colours) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (uvs) h += "property float s\nproperty float t\n";
  h += "element face " + std::to_string(m.faces.size()) + "\n";
  h += "property list uchar int vertex_indices\nend_header\n";

  const std::size_t stride =
      12 + (normals ? 12 : 0) + (refl ? 4 : 0) + (colours ? 3 : 0) + (uvs ? 8 : 0);
  std::vector<std::uint8_t> out;
  out.reserve(h.size() + n * stride + m.faces.size() * 13);
  ply::PutText(out, h);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) ply::PutF32(out, m.vertices[i][k]);
    if (normals) {
      for (int k = 0; k < 3; ++k) ply::PutF32(out, m.normals[i][k]);
    }
    if (refl) ply::PutF32(out, m.reflectance[i]);
    if (colours) {
      for (int k = 0; k < 3; ++k) ply::PutU8(out, ToByte(m.colours[i][k]));
    }
    if (uvs) {
      ply::PutF32(out, m.uvs[i][0]);
      ply::PutF32(out, m.uvs[i][1]);
    }
  }
  for (const Eigen::Vector3i& f : m.faces) {
    ply::PutU8(out, 3);
    for (int k = 0; k < 3; ++k) ply::PutI32(out, f[k]);
  }
  return out;
}

Status WriteMeshPly(const std::string& path, const TriMesh& mesh) {
  ER_RETURN_IF_ERROR(mesh.Validate(path));
  return WriteFileAtomic(path, MeshPlyBytes(mesh));
}

Status ReadMeshPly(const std::string& path, TriMesh& out) {
  std::string data;
  ER_RETURN_IF_ERROR(ReadFile(path, data));
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(data.data()),
                                            data.size());
  ply::Header header;
  ER_RETURN_IF_ERROR(ply::ParseHeader(bytes, path, header));
  const int vi = header.Find("vertex");
  if (vi < 0) return Status(Code::kDataLoss, path + ": no vertex element");
  const std::uint64_t vertex_count = header.elements[vi].count;
  if (vertex_count > static_cast<std::uint64_t>(INT_MAX)) {
    return Status(Code::kUnsupported, path + ": too many vertices");
  }
  TriMesh m;
  ply::BodyReader body(bytes, header, path);
  bool have_vertices = false;
  bool have_faces = false;
  for (const ply::Element& e : header.elements) {
    if (e.name == "vertex" && !have_vertices) {
      have_vertices = true;
      ER_RETURN_IF_ERROR(ReadVertices(body, e, path, m));
    } else if (e.name == "face" && !have_faces) {
      have_faces = true;
      ER_RETURN_IF_ERROR(ReadFaces(body, e, vertex_count, path, m));
    } else {
      ER_RETURN_IF_ERROR(body.Skip(e));
    }
  }
  Status s = m.Validate(path);
  if (!s.ok()) return Status(Code::kDataLoss, s.message());
  out = std::move(m);
  return Status::Ok();
}

}  // namespace er
