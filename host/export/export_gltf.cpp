// --format gltf: OUT/mesh.glb, one glTF 2.0 binary: the mesh with every corner its own vertex
// (POSITION, NORMAL, TEXCOORD_0 into the baked texture, _REFLECTANCE: the laser reflectance per
// vertex, an application attribute), uint32 indices, the texture as an embedded PNG. glTF is
// metres and y-up: the root node turns our z-up world by -90 degrees about x.
#include <cmath>
#include <cstring>

#include "common/atomic_file.h"
#include "common/image_io.h"
#include "host/export/export_formats.h"
#include "host/export/mesh_corners.h"

namespace er {
namespace {

constexpr int kFloat = 5126, kUint32 = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr int kLinear = 9729, kClampToEdge = 33071;

// The binary chunk, one buffer view after another, each 4-byte aligned.
struct BinBuilder {
  std::vector<std::uint8_t> bytes;
  nlohmann::json views = nlohmann::json::array();

  int Add(const void* data, std::size_t size, int target) {
    while (bytes.size() % 4) bytes.push_back(0);
    nlohmann::json v = {{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", size}};
    if (target) v["target"] = target;
    bytes.insert(bytes.end(), static_cast<const std::uint8_t*>(data), static_cast<const std::uint8_t*>(data) + size);
    views.push_back(v);
    return static_cast<int>(views.size()) - 1;
  }
};

void PutU32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  const std::size_t at = b.size();
  b.resize(at + 4);
  std::memcpy(b.data() + at, &v, 4);
}

}  // namespace

nlohmann::json WriteGltfExport(const ExportInputs& in, const std::string& out) {
  const MeshCorners c = SplitCorners(in.mesh, in.texture->atlas);
  const std::size_t n = c.positions.size();
  std::vector<std::uint32_t> indices(n);
  for (std::size_t i = 0; i < n; ++i) indices[i] = static_cast<std::uint32_t>(i);
  Eigen::Vector3f lo = c.positions[0], hi = c.positions[0];
  for (const Eigen::Vector3f& p : c.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const std::vector<std::uint8_t> png = EncodePng(in.texture->image);

  BinBuilder bin;
  nlohmann::json accessors = nlohmann::json::array();
  auto accessor = [&](int view, int type, std::size_t count, const char* shape) {
    accessors.push_back({{"bufferView", view}, {"componentType", type}, {"count", count}, {"type", shape}});
    return static_cast<int>(accessors.size()) - 1;
  };
  const int pos = accessor(bin.Add(c.positions.data(), n * 12, kArrayBuffer), kFloat, n, "VEC3");
  accessors[pos]["min"] = {lo.x(), lo.y(), lo.z()};
  accessors[pos]["max"] = {hi.x(), hi.y(), hi.z()};
  nlohmann::json attributes = {{"POSITION", pos}};
  attributes["NORMAL"] = accessor(bin.Add(c.normals.data(), n * 12, kArrayBuffer), kFloat, n, "VEC3");
  attributes["TEXCOORD_0"] = accessor(bin.Add(c.uvs.data(), n * 8, kArrayBuffer), kFloat, n, "VEC2");
  if (!c.reflectance.empty())
    attributes["_REFLECTANCE"] = accessor(bin.Add(c.reflectance.data(), n * 4, kArrayBuffer), kFloat, n, "SCALAR");
  const int idx = accessor(bin.Add(indices.data(), n * 4, kElementArrayBuffer), kUint32, n, "SCALAR");
  const int image_view = bin.Add(png.data(), png.size(), 0);
  while (bin.bytes.size() % 4) bin.bytes.push_back(0);

  const double h = std::sqrt(0.5);
  nlohmann::json j = {
      {"asset", {{"version", "2.0"}, {"generator", "EigenRig etex export"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}, {"name", "object"}, {"rotation", {-h, 0.0, 0.0, h}}}}},
      {"meshes", {{{"primitives", {{{"attributes", attributes}, {"indices", idx}, {"material", 0}, {"mode", 4}}}}}}},
      {"materials",
       {{{"name", "baked at " + std::to_string(in.texture_angle_deg) + " deg"},
         {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}}}},
      {"textures", {{{"sampler", 0}, {"source", 0}}}},
      {"samplers", {{{"magFilter", kLinear}, {"minFilter", kLinear}, {"wrapS", kClampToEdge}, {"wrapT", kClampToEdge}}}},
      {"images", {{{"bufferView", image_view}, {"mimeType", "image/png"}}}},
      {"accessors", accessors},
      {"bufferViews", bin.views},
      {"buffers", {{{"byteLength", bin.bytes.size()}}}},
  };
  std::string text = j.dump();
  while (text.size() % 4) text += ' ';

  std::vector<std::uint8_t> glb;
  PutU32(glb, 0x46546C67);  // "glTF"
  PutU32(glb, 2);
  PutU32(glb, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + bin.bytes.size()));
  PutU32(glb, static_cast<std::uint32_t>(text.size()));
  PutU32(glb, 0x4E4F534A);  // "JSON"
  glb.insert(glb.end(), text.begin(), text.end());
  PutU32(glb, static_cast<std::uint32_t>(bin.bytes.size()));
  PutU32(glb, 0x004E4942);  // "BIN\0"
  glb.insert(glb.end(), bin.bytes.begin(), bin.bytes.end());
  const std::string path = out + "/mesh.glb";
  ThrowIfError(WriteFileAtomic(path, glb));
  return {{"file", path}, {"vertices", n}, {"triangles", in.mesh.faces.size()}, {"bytes", glb.size()},
          {"texture_px", in.texture->image.width}};
}

}  // namespace er
