#include "host/import/scan_import.h"

#include <cmath>
#include <filesystem>

#include "common/mesh.h"
#include "common/range_scan.h"
#include "host/import/obj_reader.h"
#include "host/import/range_dataset.h"

namespace er {

namespace fs = std::filesystem;

Status ScanImportOptions::Check() const {
  if (files.empty()) return {Code::kInvalidArgument, "no files to import"};
  if (!angles_deg.empty() && angles_deg.size() != files.size())
    return {Code::kInvalidArgument, std::to_string(angles_deg.size()) + " angle" +
                                        (angles_deg.size() == 1 ? "" : "s") + " for " +
                                        std::to_string(files.size()) + " file" +
                                        (files.size() == 1 ? "" : "s") +
                                        " (--angles needs one per file, \"?\" for an unknown one)"};
  for (const auto& a : angles_deg)
    if (a && !std::isfinite(*a)) return {Code::kInvalidArgument, "angles must be finite"};
  if (axis && (!axis->allFinite() || axis->norm() < 1e-9))
    return {Code::kInvalidArgument, "axis must be a non-zero direction"};
  if (!view_direction.allFinite() || view_direction.norm() < 1e-9)
    return {Code::kInvalidArgument, "view_direction must be a non-zero direction"};
  if (out.empty()) return {Code::kInvalidArgument, "no output folder (--out)"};
  return Status::Ok();
}

std::vector<double> ParseNumberList(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(pos, end - pos);
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(v))
      throw Error(what + ": \"" + item + "\" is not a number (expected a comma-separated list)");
    out.push_back(v);
    pos = end + 1;
  }
  return out;
}

std::vector<std::optional<double>> ParseAngleList(const std::string& text,
                                                  const std::string& what) {
  std::vector<std::optional<double>> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(pos, end - pos);
    if (item == "?")
      out.push_back(std::nullopt);
    else
      out.push_back(ParseNumberList(item, what).front());
    pos = end + 1;
  }
  return out;
}

namespace {

void CheckFiles(const ScanImportOptions& o) {
  ThrowIfError(o.Check());
  std::error_code ec;
  for (const std::string& f : o.files)
    if (!fs::is_regular_file(f, ec)) throw Error(f + ": no such file", Code::kNotFound);
}

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

std::optional<double> AngleOf(const ScanImportOptions& o, std::size_t i) {
  return o.angles_deg.empty() ? std::nullopt : o.angles_deg[i];
}

}  // namespace

void ImportStanfordRange(const ScanImportOptions& o) {
  CheckFiles(o);
  std::vector<ImportedScan> scans;
  for (std::size_t i = 0; i < o.files.size(); ++i) {
    RangeScan scan;
    ThrowIfError(ReadRangeScanPly(o.files[i], scan));
    if (scan.ValidCount() == 0) throw Error(o.files[i] + ": the range grid holds no points");
    ImportedScan s;
    s.source = o.files[i];
    s.bytes = RangeScanPlyBytes(scan);
    s.pixel_format = kRangeGridFormat;
    s.width = scan.cols;
    s.height = scan.rows;
    s.angle_deg = AngleOf(o, i);
    scans.push_back(std::move(s));
  }
  nlohmann::json import = {{"format", "stanford-range"},
                           {"scanner", "parallel"},
                           {"view_direction", Vec(o.view_direction.normalized())}};
  if (o.axis) import["axis_scan"] = Vec(o.axis->normalized());
  WriteRangeDataset(o.out, ImportSessionId("stanford", o.out), scans, import);
}

void ImportPointClouds(const ScanImportOptions& o, const std::string& format) {
  if (format != "ply" && format != "obj")
    throw Error("unknown point-cloud format \"" + format + "\" (ply or obj)");
  CheckFiles(o);
  std::vector<ImportedScan> scans;
  for (std::size_t i = 0; i < o.files.size(); ++i) {
    TriMesh m;
    ThrowIfError(format == "ply" ? ReadMeshPly(o.files[i], m) : ReadObj(o.files[i], m));
    ThrowIfError(m.Validate(o.files[i]));
    if (m.vertices.empty()) throw Error(o.files[i] + ": no vertices");
    // Only what reconstruct uses: points, normals, reflectance, faces.
    m.colours.clear();
    m.uvs.clear();
    ImportedScan s;
    s.source = o.files[i];
    s.bytes = MeshPlyBytes(m);
    s.pixel_format = kRangeMeshFormat;
    s.width = static_cast<int>(m.vertices.size());
    s.height = 1;
    s.angle_deg = AngleOf(o, i);
    scans.push_back(std::move(s));
  }
  nlohmann::json import = {{"format", format}, {"scanner", "none"}};
  if (o.axis) import["axis_scan"] = Vec(o.axis->normalized());
  WriteRangeDataset(o.out, ImportSessionId(format, o.out), scans, import);
}

}  // namespace er
