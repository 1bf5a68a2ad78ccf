#include "common/range_scan.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>

#include "common/atomic_file.h"
#include "common/log.h"
#include "common/ply_format.h"

namespace er {
namespace {

// "num_cols 512" from the obj_info lines; false when absent.
bool ObjInfoInt(const ply::Header& h, std::string_view key, long long& out, bool& malformed) {
  for (const std::string& line : h.obj_info) {
    std::string_view s(line);
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    if (s.substr(0, key.size()) != key) continue;
    s.remove_prefix(key.size());
    if (!s.empty() && s.front() != ' ' && s.front() != '\t') continue;  // "num_cols_x"
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
      s.remove_suffix(1);
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    malformed = ec != std::errc() || p != s.data() + s.size();
    return true;
  }
  return false;
}

}  // namespace

void RangeScan::Resize(int r, int c) {
  rows = r;
  cols = c;
  const std::size_t n =
      static_cast<std::size_t>(std::max(r, 0)) * static_cast<std::size_t>(std::max(c, 0));
  points.assign(n, Eigen::Vector3f::Zero());
  reflectance.assign(n, 0.0f);
  valid.assign(n, 0);
}

std::size_t RangeScan::ValidCount() const {
  return static_cast<std::size_t>(
      std::count_if(valid.begin(), valid.end(), [](std::uint8_t v) { return v != 0; }));
}

std::vector<std::uint8_t> RangeScanPlyBytes(const RangeScan& scan) {
  const std::size_t cells =
      static_cast<std::size_t>(std::max(scan.rows, 0)) * std::max(scan.cols, 0);
  // A cell counts only when all three arrays cover it, so a short array never reads past its end.
  auto is_valid = [&](std::size_t i) {
    return i < scan.valid.size() && scan.valid[i] != 0 && i < scan.points.size();
  };
  std::size_t n = 0;
  for (std::size_t i = 0; i < cells; ++i) n += is_valid(i) ? 1 : 0;

  std::string h = "ply\nformat binary_little_endian 1.0\ncomment EigenRig range scan\n";
  h += "obj_info num_cols " + std::to_string(scan.cols) + "\n";
  h += "obj_info num_rows " + std::to_string(scan.rows) + "\n";
  h += "element vertex " + std::to_string(n) + "\n";
  h += "property float x\nproperty float y\nproperty float z\nproperty float intensity\n";
  h += "element range_grid " + std::to_string(cells) + "\n";
  h += "property list uchar int vertex_indices\nend_header\n";

  std::vector<std::uint8_t> out;
  out.reserve(h.size() + n * 16 + cells + n * 4);
  ply::PutText(out, h);
  for (std::size_t i = 0; i < cells; ++i) {
    if (!is_valid(i)) continue;
    for (int k = 0; k < 3; ++k) ply::PutF32(out, scan.points[i][k]);
    ply::PutF32(out, i < scan.reflectance.size() ? scan.reflectance[i] : 0.0f);
  }
  std::int32_t next = 0;
  for (std::size_t i = 0; i < cells; ++i) {
    if (!is_valid(i)) {
      ply::PutU8(out, 0);
      continue;
    }
    ply::PutU8(out, 1);
    ply::PutI32(out, next++);
  }
  return out;
}

Status ParseRangeScanPly(std::span<const std::uint8_t> bytes, const std::string& name,
                         RangeScan& out) {
  ply::Header header;
  ER_RETURN_IF_ERROR(ply::ParseHeader(bytes, name, header));
  auto bad = [&](const std::string& what) { return Status(Code::kDataLoss, name + ": " + what); };

  long long rows = 0, cols = 0;
  bool malformed = false;
  if (!ObjInfoInt(header, "num_rows", rows, malformed))
    return bad("no obj_info num_rows (not a range image)");
  if (malformed) return bad("obj_info num_rows is not a number");
  if (!ObjInfoInt(header, "num_cols", cols, malformed))
    return bad("no obj_info num_cols (not a range image)");
  if (malformed) return bad("obj_info num_cols is not a number");
  if (rows <= 0 || cols <= 0 || rows > INT_MAX || cols > INT_MAX || rows * cols > INT_MAX) {
    return bad("bad grid size " + std::to_string(rows) + " x " + std::to_string(cols));
  }
  const int vi = header.Find("vertex");
  const int gi = header.Find("range_grid");
  if (vi < 0) return bad("no vertex element");
  if (gi < 0) return bad("no range_grid element (not a range image)");
  const ply::Element& ve = header.elements[vi];
  const ply::Element& ge = header.elements[gi];
  const std::uint64_t cells = static_cast<std::uint64_t>(rows) * static_cast<std::uint64_t>(cols);
  if (ge.count != cells) {
    return bad("range_grid has " + std::to_string(ge.count) + " cells, but the grid is " +
               std::to_string(rows) + " rows x " + std::to_string(cols) + " cols");
  }
  const int x = ve.Find({"x"}), y = ve.Find({"y"}), z = ve.Find({"z"});
  const int refl = ve.Find({"intensity", "reflectance"});
  if (x < 0 || y < 0 || z < 0) return bad("element vertex has no x y z properties");
  const int list = ge.Find({"vertex_indices", "vertex_index"});
  if (list < 0 || !ge.properties[list].is_list) return bad("range_grid has no vertex_indices list");

  // Both counts were checked against the file size by ParseHeader, so reserving is safe.
  std::vector<Eigen::Vector3f> vpoints;
  std::vector<float> vrefl;
  std::vector<std::int32_t> cell_vertex;  // -1 for an empty cell
  bool have_vertices = false, have_grid = false;
  ply::BodyReader body(bytes, header, name);
  std::vector<double> s;
  std::vector<double> idx;
  for (const ply::Element& e : header.elements) {
    if (&e == &ve && !have_vertices) {
      have_vertices = true;
      vpoints.reserve(e.count);
      vrefl.reserve(e.count);
      s.resize(e.properties.size());
      for (std::uint64_t i = 0; i < e.count; ++i) {
        ER_RETURN_IF_ERROR(body.Read(e, i, s.data(), -1, nullptr));
        const Eigen::Vector3f p(static_cast<float>(s[x]), static_cast<float>(s[y]),
                                static_cast<float>(s[z]));
        const float r = refl >= 0 ? static_cast<float>(s[refl]) : 0.0f;
        if (!p.allFinite() || !std::isfinite(r))
          return Status(Code::kDataLoss, body.Where(e, i) + ": value not finite");
        vpoints.push_back(p);
        vrefl.push_back(r);
      }
    } else if (&e == &ge && !have_grid) {
      have_grid = true;
      cell_vertex.reserve(e.count);
      s.resize(e.properties.size());
      for (std::uint64_t i = 0; i < e.count; ++i) {
        ER_RETURN_IF_ERROR(body.Read(e, i, s.data(), list, &idx));
        if (idx.size() > 1) {
          return Status(Code::kDataLoss, body.Where(e, i) + ": grid cell lists " +
                                             std::to_string(idx.size()) +
                                             " vertices (0 or 1 allowed)");
        }
        if (idx.empty()) {
          cell_vertex.push_back(-1);
          continue;
        }
        if (!(idx[0] >= 0 && idx[0] < static_cast<double>(ve.count))) {
          return Status(Code::kDataLoss, body.Where(e, i) + ": vertex index " +
                                             std::to_string(static_cast<long long>(idx[0])) +
                                             " out of range (" + std::to_string(ve.count) +
                                             " vertices)");
        }
        cell_vertex.push_back(static_cast<std::int32_t>(idx[0]));
      }
    } else {
      ER_RETURN_IF_ERROR(body.Skip(e));
    }
  }
  if (refl < 0) {
    Log("ply")->debug("{}: no intensity in the range scan; reflectance set to 0", name);
  }

  RangeScan scan;
  scan.Resize(static_cast<int>(rows), static_cast<int>(cols));
  for (std::size_t i = 0; i < cell_vertex.size(); ++i) {
    if (cell_vertex[i] < 0) continue;
    scan.points[i] = vpoints[cell_vertex[i]];
    scan.reflectance[i] = vrefl[cell_vertex[i]];
    scan.valid[i] = 1;
  }
  out = std::move(scan);
  return Status::Ok();
}

Status ReadRangeScanPly(const std::string& path, RangeScan& out) {
  std::string data;
  ER_RETURN_IF_ERROR(ReadFile(path, data));
  return ParseRangeScanPly(std::span<const std::uint8_t>(
                               reinterpret_cast<const std::uint8_t*>(data.data()), data.size()),
                           path, out);
}

}  // namespace er
