#pragma once
// The formats `etex export` writes, one row each: its name, what it needs besides the mesh, and
// its writer (one file per format, export_<name>.cpp). Nothing else branches on the format.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/mesh.h"
#include "common/poses.h"
#include "host/export/texture_bake.h"

namespace er {

enum class ExportFormat { kColmap, kNerf, kGltf, kStl, kObj };

// What a writer gets. The world frame is the object's (common/geometry.h), in metres.
struct ExportInputs {
  std::string dataset;               // the frames' files are relative to it
  TriMesh mesh;
  PosesFile poses;                   // empty unless the format needs poses
  std::optional<BakedTexture> texture;  // set when the format needs a texture
  double texture_angle_deg = 0;      // the table angle the texture shows
};

struct ExportFormatRow {
  ExportFormat format;
  const char* name;
  const char* what;   // one line for --help and the doc
  bool needs_poses;   // the frames, their poses and images
  bool needs_texture; // a model to bake the texture from
  // Writes into `out` (an existing folder); returns a summary of what it wrote. Throws er::Error.
  nlohmann::json (*write)(const ExportInputs& in, const std::string& out);
};

const std::vector<ExportFormatRow>& ExportFormats();
const ExportFormatRow& ExportFormatInfo(ExportFormat f);
// Throws er::Error (kInvalidArgument) naming the formats.
ExportFormat ParseExportFormat(const std::string& name);
// "colmap|nerf|gltf|stl|obj".
std::string ExportFormatNames();

// The writers, one per file.
nlohmann::json WriteColmapExport(const ExportInputs& in, const std::string& out);
nlohmann::json WriteNerfExport(const ExportInputs& in, const std::string& out);
nlohmann::json WriteGltfExport(const ExportInputs& in, const std::string& out);
nlohmann::json WriteStlExport(const ExportInputs& in, const std::string& out);
nlohmann::json WriteObjExport(const ExportInputs& in, const std::string& out);

// Millimetres per world unit (metres): STL and OBJ are read by slicers and CAD in millimetres.
inline constexpr double kMillimetresPerWorldUnit = 1000.0;

}  // namespace er
