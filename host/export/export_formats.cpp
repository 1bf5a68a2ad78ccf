#include "host/export/export_formats.h"

#include "common/status.h"

namespace er {
namespace {

const std::vector<ExportFormatRow> kFormats = {
    {ExportFormat::kColmap, "colmap", "COLMAP text model (sparse/0: cameras, images, points3D from the mesh) and the images",
     true, false, &WriteColmapExport},
    {ExportFormat::kNerf, "nerf", "nerfstudio transforms.json (OPENCV camera, camera-to-world), images and silhouette masks",
     true, false, &WriteNerfExport},
    {ExportFormat::kGltf, "gltf", "glTF 2.0 binary (.glb): the mesh, the texture baked at --angle, per-vertex reflectance",
     false, true, &WriteGltfExport},
    {ExportFormat::kStl, "stl", "binary STL of the mesh in millimetres (slicers)", false, false, &WriteStlExport},
    {ExportFormat::kObj, "obj", "Wavefront OBJ of the mesh in millimetres with the texture baked at --angle (CAD)",
     false, true, &WriteObjExport},
};

}  // namespace

const std::vector<ExportFormatRow>& ExportFormats() { return kFormats; }

const ExportFormatRow& ExportFormatInfo(ExportFormat f) {
  for (const ExportFormatRow& r : kFormats)
    if (r.format == f) return r;
  throw Error("unknown export format");
}

std::string ExportFormatNames() {
  std::string s;
  for (const ExportFormatRow& r : kFormats) s += (s.empty() ? "" : "|") + std::string(r.name);
  return s;
}

ExportFormat ParseExportFormat(const std::string& name) {
  for (const ExportFormatRow& r : kFormats)
    if (name == r.name) return r.format;
  throw Error("export format \"" + name + "\": expected " + ExportFormatNames());
}

}  // namespace er
