#include "host/cells/cell_model_meta.h"

#include <fstream>
#include <iterator>

#include "common/crc32c.h"

namespace er {

nlohmann::json CellModelMeta::ToJson() const {
  nlohmann::json poses_j = nlohmann::json::array();
  for (const CellFrame& p : poses)
    poses_j.push_back({{"seq", p.seq}, {"file", p.file}, {"light_id", p.light_id},
                       {"table_angle_deg", p.table_angle_deg},
                       {"cam_from_world", PoseToJson(p.cam_from_world)},
                       {"intrinsics", IntrinsicsToJson(p.intrinsics)}});
  nlohmann::json size = {{"mode", CellSizeModeName(cell_size)}, {"texel_px", texel_px},
                         {"max_side", max_side}, {"fixed_side", fixed_side}};
  if (cell_size == CellSizeMode::kChart)
    size["chart"] = {{"normal_dot", chart.normal_dot}, {"max_faces", chart.max_faces}, {"gutter", chart.gutter},
                     {"rim", chart.rim}};
  return {{"format", kCellModelFormat},
          {"mesh", {{"path", mesh_path}, {"crc32c", mesh_crc32c}, {"bytes", mesh_bytes}, {"faces", faces}}},
          {"layout", {{"grid", "right-triangle"}, {"texel", "((i+1/3)/S, (j+1/3)/S)"},
                      {"chroma", ChromaLayoutName(chroma)}, {"row", "Y[N] Cr[B] Cb[B]"},
                      {"colour", "YCrCb BT.601 full range"}, {"side_in", "extra[0]"}}},
          {"cell_size", size},
          {"lights", lights},
          {"light_id", lights.empty() ? -1 : lights.front()},
          {"dataset", dataset},
          {"poses", poses_j},
          {"options", options}};
}

CellModelMeta CellModelMeta::FromJson(const nlohmann::json& j) {
  try {
    if (j.value("format", "") != kCellModelFormat)
      throw Error(std::string("model meta: format is not ") + kCellModelFormat, Code::kDataLoss);
    CellModelMeta m;
    const auto& mesh = j.at("mesh");
    m.mesh_path = mesh.at("path").get<std::string>();
    m.mesh_crc32c = mesh.at("crc32c").get<std::uint32_t>();
    m.mesh_bytes = mesh.at("bytes").get<std::uint64_t>();
    m.faces = mesh.at("faces").get<std::uint64_t>();
    m.chroma = ParseChromaLayout(j.at("layout").at("chroma").get<std::string>().c_str());
    const auto& cs = j.at("cell_size");
    m.cell_size = ParseCellSizeMode(cs.at("mode").get<std::string>());
    m.texel_px = cs.at("texel_px").get<double>();
    m.max_side = cs.at("max_side").get<int>();
    m.fixed_side = cs.at("fixed_side").get<int>();
    if (m.cell_size == CellSizeMode::kChart) {
      const auto& c = cs.at("chart");
      m.chart.normal_dot = c.at("normal_dot").get<double>();
      m.chart.max_faces = c.at("max_faces").get<int>();
      m.chart.gutter = c.at("gutter").get<double>();
      m.chart.rim = c.value("rim", 0.0);  // models before the rim have none
      m.chart.texel_px = m.texel_px;
      m.chart.chroma = m.chroma;
      if (Status s = m.chart.Check(); !s.ok()) throw Error("model meta: cell_size.chart: " + s.message(), Code::kDataLoss);
    }
    if (j.contains("lights"))
      m.lights = j.at("lights").get<std::vector<int>>();
    else
      m.lights = {j.at("light_id").get<int>()};
    if (m.lights.empty()) throw Error("model meta: \"lights\" is empty", Code::kDataLoss);
    m.dataset = j.value("dataset", "");
    for (const auto& p : j.at("poses")) {
      CellFrame f;
      f.seq = p.at("seq").get<std::uint64_t>();
      f.file = p.at("file").get<std::string>();
      f.light_id = p.at("light_id").get<int>();
      f.table_angle_deg = p.at("table_angle_deg").get<double>();
      ThrowIfError(PoseFromJson(p.at("cam_from_world"), f.cam_from_world, "poses[].cam_from_world"));
      ThrowIfError(IntrinsicsFromJson(p.at("intrinsics"), f.intrinsics, "poses[].intrinsics"));
      m.poses.push_back(std::move(f));
    }
    m.options = j.value("options", nlohmann::json::object());
    return m;
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("model meta: ") + e.what(), Code::kDataLoss);
  }
}

void FileChecksum(const std::string& path, std::uint32_t& crc, std::uint64_t& bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read", Code::kNotFound);
  std::vector<char> buf(1 << 20);
  crc = 0;
  bytes = 0;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize n = in.gcount();
    if (n <= 0) break;
    crc = Crc32c(crc, buf.data(), static_cast<std::size_t>(n));
    bytes += static_cast<std::uint64_t>(n);
  }
}

}  // namespace er
