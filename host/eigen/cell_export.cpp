#include "host/eigen/cell_export.h"

#include <cstdio>
#include <cstring>
#include <regex>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"

namespace er {
namespace {

void Check(const Status& s) {
  if (!s.ok()) throw Error(s);
}

}  // namespace

void WriteNpy(const std::string& path, const Eigen::MatrixXf& X) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                       std::to_string(X.rows()) + ", " + std::to_string(X.cols()) + "), }";
  // Preamble (10 bytes) + header + '\n' padded with spaces to a multiple of 64.
  const std::size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header.push_back('\n');
  std::vector<std::uint8_t> bytes = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0,
                                     static_cast<std::uint8_t>(header.size() & 0xff),
                                     static_cast<std::uint8_t>(header.size() >> 8)};
  bytes.insert(bytes.end(), header.begin(), header.end());
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = X;
  const auto* p = reinterpret_cast<const std::uint8_t*>(rm.data());
  Check(WriteFileAtomic(path, std::span<const std::uint8_t>(bytes),
                        std::span<const std::uint8_t>(p, static_cast<std::size_t>(rm.size()) * 4)));
}

Eigen::MatrixXf ReadNpy(const std::string& path) {
  std::string b;
  Check(ReadFile(path, b));
  auto bad = [&](const std::string& what) { return Error(path + ": " + what, Code::kDataLoss); };
  if (b.size() < 10 || std::memcmp(b.data(), "\x93NUMPY", 6) != 0) throw bad("not an NPY file");
  const int major = static_cast<unsigned char>(b[6]);
  std::size_t hlen = 0, start = 0;
  if (major == 1) {
    hlen = static_cast<unsigned char>(b[8]) | (static_cast<unsigned char>(b[9]) << 8);
    start = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) throw bad("truncated NPY header");
    for (int i = 0; i < 4; ++i) hlen |= static_cast<std::size_t>(static_cast<unsigned char>(b[8 + i])) << (8 * i);
    start = 12;
  } else {
    throw bad("unknown NPY version " + std::to_string(major));
  }
  if (b.size() < start + hlen) throw bad("truncated NPY header");
  const std::string h = b.substr(start, hlen);
  std::smatch m;
  if (!std::regex_search(h, m, std::regex("'descr':\\s*'<f4'"))) throw bad("dtype is not '<f4'");
  const bool fortran = std::regex_search(h, std::regex("'fortran_order':\\s*True"));
  if (!std::regex_search(h, m, std::regex("'shape':\\s*\\((\\d+),\\s*(\\d+),?\\)"))) throw bad("shape is not 2-D");
  const long rows = std::stol(m[1]), cols = std::stol(m[2]);
  const std::size_t data = start + hlen;
  if (rows < 0 || cols < 0 || (b.size() - data) / 4 / std::max(1L, cols) < static_cast<std::size_t>(rows) ||
      b.size() - data != static_cast<std::size_t>(rows) * cols * 4)
    throw bad("data size does not match shape (" + std::to_string(rows) + ", " + std::to_string(cols) + ")");
  Eigen::MatrixXf X(rows, cols);
  if (fortran) {
    std::memcpy(X.data(), b.data() + data, b.size() - data);
  } else {
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm(rows, cols);
    std::memcpy(rm.data(), b.data() + data, b.size() - data);
    X = rm;
  }
  return X;
}

void ExportCells(const std::string& dir, const std::vector<CellInput>& cells) {
  Check(MakeDirs(dir));
  nlohmann::json index = {{"format", "etex-cells-1"}, {"cells", nlohmann::json::array()}};
  for (const CellInput& c : cells) {
    char file[32];
    std::snprintf(file, sizeof file, "cell_%06u.npy", c.cell_id);
    WriteNpy(dir + "/" + file, c.X);
    index["cells"].push_back({{"id", c.cell_id}, {"file", file}, {"M", c.X.rows()}, {"D", c.X.cols()},
                              {"texels", c.texels}, {"poses", c.poses}});
  }
  Check(WriteFileAtomic(dir + "/index.json", index.dump(1)));
}

std::vector<CellInput> ImportCells(const std::string& dir) {
  std::string text;
  const std::string path = dir + "/index.json";
  Check(ReadFile(path, text));
  const nlohmann::json index = nlohmann::json::parse(text, nullptr, false);
  if (index.is_discarded() || index.value("format", "") != "etex-cells-1" || !index["cells"].is_array())
    throw Error(path + ": not an etex-cells-1 index", Code::kDataLoss);
  std::vector<CellInput> cells;
  for (const auto& e : index["cells"]) {
    CellInput c;
    try {
      c.cell_id = e.at("id").get<std::uint32_t>();
      c.texels = e.value("texels", 0);
      c.poses = e.at("poses").get<std::vector<std::uint32_t>>();
      c.X = ReadNpy(dir + "/" + e.at("file").get<std::string>());
    } catch (const nlohmann::json::exception& ex) {
      throw Error(path + ": bad cell entry: " + ex.what(), Code::kDataLoss);
    }
    if (c.poses.size() != static_cast<std::size_t>(c.X.rows()))
      throw Error(path + ": cell " + std::to_string(c.cell_id) + ": poses do not match the matrix rows", Code::kDataLoss);
    cells.push_back(std::move(c));
  }
  return cells;
}

}  // namespace er
