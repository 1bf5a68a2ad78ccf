#pragma once
// Writes an imported set of scans as a dataset folder (common/dataset.h layout) with one range
// pass: range/<seq>.ply per scan, a tag per frame with its table angle, capture.json with the
// import record, and rig-config.json / calibration.json saying no rig ran it. `etex info`
// accepts it and `etex reconstruct` reads it like a rig's range pass.
//
// capture.json "import" keys (what reconstruct needs that a rig keeps in calibration.json):
//   format          "stanford-range" | "ply" | "obj"
//   files           [{seq, source, angle_known}]: where each frame came from, and whether its
//                   tag's table angle is one (false: none was given, the tag holds 0 and
//                   reconstruct registers the frame globally)
//   axis_scan       [x, y, z] or absent: the table's rotation axis (direction of table +z) in
//                   the scans' frame; absent = unknown, reconstruct estimates it
//   scanner         "parallel" (rays along -view_direction, Stanford's Cyberware) |
//                   "perspective" (a camera-like scanner at the scan frame's origin) |
//                   "none" (point clouds and meshes: no viewpoint known)
//   view_direction  [x, y, z], with "parallel": from the object toward the scanner
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace er {

// Range frames whose file is an organised range scan (common/range_scan.h), and frames whose
// file is a plain point cloud or mesh (common/mesh.h PLY layout, faces optional).
inline constexpr const char* kRangeGridFormat = "PLY";
inline constexpr const char* kRangeMeshFormat = "PLY-MESH";

struct ImportedScan {
  std::string source;               // the file it came from (for messages and capture.json)
  std::vector<std::uint8_t> bytes;  // the PLY to store
  std::string pixel_format;         // kRangeGridFormat | kRangeMeshFormat
  int width = 0;                    // grid columns, or vertex count
  int height = 0;                   // grid rows, or 1
  std::optional<double> angle_deg;  // table angle; none = unknown
  std::string laser;                // the tag's laser: the laser line that drew a line-laser profile
};

// Throws er::Error when `out` already holds a capture or a file cannot be written. `import`
// holds the keys above except files (added here). `calibration` (CalibrationConfig::ToJson), when
// given, is stored as calibration.json (tests build rig-like datasets this way); else a note
// that there is none.
void WriteRangeDataset(const std::string& out, const std::string& session_id,
                       const std::vector<ImportedScan>& scans, nlohmann::json import,
                       const nlohmann::json* calibration = nullptr);

// A session id from a folder name: "<prefix>-<name>", unsafe characters replaced by '_'.
std::string ImportSessionId(const std::string& prefix, const std::string& out);

}  // namespace er
