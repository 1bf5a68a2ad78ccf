#pragma once
// What a cell model's Model::meta holds for synthesis, interpolation and the report, and its
// JSON form (keys below). Per-cell data lives in the cell record: cell_id = triangle index,
// extra[0] = S (texels on a side), the row layout as cell_layout.h says.
//   {"format": "etex-cells-1", "mesh": {"path", "crc32c", "bytes", "faces"},
//    "layout": {"grid": "right-triangle", "texel": "((i+1/3)/S, (j+1/3)/S)", "chroma": "411",
//               "row": "Y[N] Cr[B] Cb[B]", "colour": "YCrCb BT.601 full range"},
//    "cell_size": {"mode": "fixed"|"adaptive"|"chart", "texel_px", "max_side", "fixed_side",
//                  chart mode: "chart": {"normal_dot", "max_faces", "gutter", "rim" (0 when absent)}},
//    "lights": [ids], "light_id" (the first of lights, for readers older than "lights"),
//    "dataset", "poses": [{"seq", "file", "light_id", "table_angle_deg", "cam_from_world",
//    "intrinsics"}], "options": {...}}
// Several lights: each light's frames were compressed on their own, so a triangle has one cell
// record per light, and a record's poses are all of one light (its light is that of its poses).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "host/cells/cell_frames.h"
#include "host/cells/cell_layout.h"
#include "host/cells/cell_options.h"

namespace er {

constexpr const char* kCellModelFormat = "etex-cells-1";

struct CellModelMeta {
  std::string mesh_path;        // absolute path of the mesh the cells were cut from
  std::uint32_t mesh_crc32c = 0;  // of the mesh file's bytes: synthesis refuses another mesh
  std::uint64_t mesh_bytes = 0;
  std::uint64_t faces = 0;
  ChromaLayout chroma = ChromaLayout::k411;
  CellSizeMode cell_size = CellSizeMode::kFixed;
  double texel_px = 1.0;
  int max_side = 0;
  int fixed_side = 0;           // S of every cell in fixed mode; largest S in adaptive mode
  ChartOptions chart;           // chart mode: the options the charts were grown with
  // Light ids of the colour passes in the model, ascending (one entry for a single-light
  // model; {-1} when the capture's tags carried no light). Files older than the list hold one
  // "light_id": read as {light_id}.
  std::vector<int> lights;
  std::string dataset;
  std::vector<CellFrame> poses;  // the model's pose table: row poses[] index into it
  nlohmann::json options = nlohmann::json::object();

  nlohmann::json ToJson() const;
  // Throws er::Error naming what is missing or wrong.
  static CellModelMeta FromJson(const nlohmann::json& j);
};

// CRC32C and size of a file's bytes (throws er::Error when unreadable).
void FileChecksum(const std::string& path, std::uint32_t& crc, std::uint64_t& bytes);

}  // namespace er
