#include "host/import/obj_reader.h"

#include <charconv>
#include <cmath>
#include <sstream>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"

namespace er {
namespace {

std::vector<std::string_view> Words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

bool Number(std::string_view w, double& v) {
  // from_chars for double is in libstdc++ 11+; it takes no leading '+', which OBJ writers emit.
  if (!w.empty() && w[0] == '+') w.remove_prefix(1);
  const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
  return r.ec == std::errc() && r.ptr == w.data() + w.size() && std::isfinite(v);
}

bool Integer(std::string_view w, long& v) {
  const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
  return r.ec == std::errc() && r.ptr == w.data() + w.size();
}

}  // namespace

Status ParseObj(const std::string& text, const std::string& name, TriMesh& out) {
  out = TriMesh{};
  std::vector<Eigen::Vector3f> normals;
  std::vector<std::pair<int, std::vector<long>>> faces;  // (line, 1-based or negative indices)
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    const std::vector<std::string_view> w = Words(line);
    if (w.empty() || w[0][0] == '#') continue;
    auto where = [&] { return name + ": line " + std::to_string(line_no) + ": "; };
    if (w[0] == "v" || w[0] == "vn") {
      if (w.size() < 4)
        return {Code::kDataLoss, where() + "\"" + std::string(w[0]) + "\" needs 3 numbers, has " +
                                     std::to_string(w.size() - 1)};
      double x[3];
      for (int k = 0; k < 3; ++k)
        if (!Number(w[k + 1], x[k]))
          return {Code::kDataLoss, where() + "\"" + std::string(w[k + 1]) + "\" is not a number"};
      for (std::size_t k = 4; k < w.size(); ++k) {
        double extra;
        if (!Number(w[k], extra))
          return {Code::kDataLoss, where() + "\"" + std::string(w[k]) + "\" is not a number"};
      }
      const Eigen::Vector3f p{float(x[0]), float(x[1]), float(x[2])};
      (w[0] == "v" ? out.vertices : normals).push_back(p);
    } else if (w[0] == "f") {
      if (w.size() < 4)
        return {Code::kDataLoss, where() + "a face needs at least 3 vertices, has " +
                                     std::to_string(w.size() - 1)};
      std::vector<long> idx;
      for (std::size_t k = 1; k < w.size(); ++k) {
        const std::string_view v = w[k].substr(0, w[k].find('/'));
        long i = 0;
        if (!Integer(v, i) || i == 0)
          return {Code::kDataLoss, where() + "\"" + std::string(w[k]) + "\" is not a vertex index"};
        idx.push_back(i);
      }
      faces.push_back({line_no, std::move(idx)});
    }
  }
  // Indices resolve against the vertices read so far (negative ones), checked at the end.
  const long nv = static_cast<long>(out.vertices.size());
  for (const auto& [line, idx] : faces) {
    std::vector<int> r;
    for (long i : idx) {
      const long z = i > 0 ? i - 1 : nv + i;
      if (z < 0 || z >= nv)
        return {Code::kDataLoss, name + ": line " + std::to_string(line) + ": vertex index " +
                                     std::to_string(i) + " out of range (" + std::to_string(nv) +
                                     " vertices)"};
      r.push_back(static_cast<int>(z));
    }
    for (std::size_t k = 1; k + 1 < r.size(); ++k) out.faces.emplace_back(r[0], r[k], r[k + 1]);
  }
  if (out.vertices.empty()) return {Code::kDataLoss, name + ": no vertices (\"v\" lines)"};
  if (out.faces.empty() && normals.size() == out.vertices.size()) {
    out.normals = normals;
    for (auto& n : out.normals) n.normalize();
  }
  return Status::Ok();
}

Status ReadObj(const std::string& path, TriMesh& out) {
  std::string text;
  if (Status s = ReadFile(path, text); !s.ok()) return s;
  return ParseObj(text, path, out);
}

}  // namespace er
