// Version 2 cell records: varint sizes, poses as runs / bitmask / list (whichever is shortest),
// the mean quantised like V and G, per-column delta coding along the rows where it gives smaller
// codes (G varies smoothly with the table angle), 16-bit codes split into byte planes so zstd's
// entropy stage sees the near-constant high bytes together (docs/model-format.md).
#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <limits>

#include "host/eigen/column_codes.h"
#include "host/eigen/model_record.h"

namespace er::model_record {
namespace {

enum PoseCode : std::uint8_t { kPoseRuns = 0, kPoseBitmask = 1, kPoseList = 2 };


// An array: u8 bits (0 = float32, 8, 16); float32 column-major, or per column (f32 offset,
// f32 step, u8 mode) then the codes column-major, as byte planes (low bytes, then high bytes).
// min_step(j): the coarsest step column j may take (0 = from the code width alone).
void PutArray(ByteWriter& w, const float* data, std::size_t rows, std::size_t cols, int bits,
              const std::function<double(std::size_t)>& min_step = {}) {
  w.Put<std::uint8_t>(static_cast<std::uint8_t>(bits));
  if (bits == 0) {
    w.PutArray<float>(std::span<const float>(data, rows * cols));
    return;
  }
  const double levels = std::ldexp(1.0, bits) - 1;
  std::vector<std::uint32_t> stored(rows * cols), codes(rows);
  for (std::size_t j = 0; j < cols; ++j) {
    const float* col = data + j * rows;
    const float lo = *std::min_element(col, col + rows), hi = *std::max_element(col, col + rows);
    const double floor_step = min_step ? min_step(j) : 0.0;
    const float step = static_cast<float>(std::max((static_cast<double>(hi) - lo) / levels,
                                                   hi > lo ? floor_step : 0.0));
    for (std::size_t i = 0; i < rows; ++i) {
      const double c = step > 0 ? std::round((col[i] - static_cast<double>(lo)) / step) : 0.0;
      codes[i] = static_cast<std::uint32_t>(std::clamp(c, 0.0, levels));
    }
    const ColumnMode mode = StoreColumn(codes, bits, stored.data() + j * rows);
    w.Put<float>(lo);
    w.Put<float>(step);
    w.Put<std::uint8_t>(mode);
  }
  PutPlanes(w, stored, bits);
}

void GetArray(ByteReader& r, float* data, std::uint64_t rows, std::uint64_t cols, const std::string& id, const char* what) {
  const int bits = r.Get<std::uint8_t>(what);
  if (bits != 0 && bits != 8 && bits != 16)
    throw Error(id + what + ": unknown code width " + std::to_string(bits) + " bits", Code::kDataLoss);
  if (bits == 0) {
    r.GetArray(data, rows * cols, what);
    return;
  }
  // Sizes below 2^32 each: rows * cols fits 64 bits, and Need divides rather than multiplies.
  r.Need(cols, 9, what);
  std::vector<float> lo(cols), step(cols);
  std::vector<std::uint8_t> mode(cols);
  for (std::uint64_t j = 0; j < cols; ++j) {
    lo[j] = r.Get<float>(what);
    step[j] = r.Get<float>(what);
    mode[j] = r.Get<std::uint8_t>(what);
    if (mode[j] > kDelta) throw Error(id + what + ": unknown column mode " + std::to_string(mode[j]), Code::kDataLoss);
  }
  const std::vector<std::uint32_t> c = GetColumnCodes(r, rows, cols, bits, mode, what);
  for (std::uint64_t j = 0; j < cols; ++j)
    for (std::uint64_t i = 0; i < rows; ++i)
      data[j * rows + i] = static_cast<float>(lo[j] + static_cast<double>(step[j]) * c[j * rows + i]);
}

}  // namespace

void PutPoses(ByteWriter& w, const std::vector<std::uint32_t>& poses, std::uint32_t pose_count) {
  std::vector<std::uint8_t> best, alt;
  {
    ByteWriter lw(best);
    lw.Put<std::uint8_t>(kPoseList);
    for (auto p : poses) lw.PutVarint(p);
  }
  if (std::adjacent_find(poses.begin(), poses.end(), std::greater_equal<>()) == poses.end()) {
    ByteWriter rw(alt);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> runs;  // start, length
    for (auto p : poses)
      if (!runs.empty() && runs.back().first + runs.back().second == p) ++runs.back().second;
      else runs.push_back({p, 1});
    rw.Put<std::uint8_t>(kPoseRuns);
    rw.PutVarint(runs.size());
    std::uint32_t end = 0;
    for (auto [start, len] : runs) {
      rw.PutVarint(start - end);
      rw.PutVarint(len - 1);
      end = start + len;
    }
    if (alt.size() < best.size()) best.swap(alt);
    alt.assign(1 + (pose_count + 7) / 8, 0);
    alt[0] = kPoseBitmask;
    for (auto p : poses) alt[1 + p / 8] |= static_cast<std::uint8_t>(1u << (p % 8));
    if (alt.size() < best.size()) best.swap(alt);
  }
  w.PutArray<std::uint8_t>(best);
}

std::vector<std::uint32_t> GetPoses(ByteReader& r, std::uint64_t M, std::uint32_t pose_count, const std::string& id) {
  const auto code = r.Get<std::uint8_t>("pose code");
  std::vector<std::uint32_t> poses;
  auto fail = [&](const std::string& what) -> void { throw Error(id + what, Code::kDataLoss); };
  if (code != kPoseList && M > pose_count)
    fail("inconsistent sizes: M = " + std::to_string(M) + " distinct poses > pose_count " + std::to_string(pose_count));
  if (code == kPoseRuns) {
    const std::uint64_t nruns = r.GetVarint("pose runs", M);
    poses.reserve(M);
    std::uint64_t end = 0;
    for (std::uint64_t i = 0; i < nruns; ++i) {
      const std::uint64_t start = end + r.GetVarint("pose run gap");
      const std::uint64_t len = r.GetVarint("pose run length") + 1;
      if (start + len > pose_count)
        fail("pose run " + std::to_string(start) + "+" + std::to_string(len) + " beyond pose_count " + std::to_string(pose_count));
      if (poses.size() + len > M) fail("inconsistent sizes: pose runs hold more than M = " + std::to_string(M) + " poses");
      for (std::uint64_t p = start; p < start + len; ++p) poses.push_back(static_cast<std::uint32_t>(p));
      end = start + len;
    }
    if (poses.size() != M) fail("inconsistent sizes: pose runs hold " + std::to_string(poses.size()) + " poses, M = " + std::to_string(M));
  } else if (code == kPoseBitmask) {
    const std::uint64_t n = (static_cast<std::uint64_t>(pose_count) + 7) / 8;
    std::vector<std::uint8_t> mask(n);
    r.GetArray(mask.data(), n, "pose bitmask");
    poses.reserve(M);
    for (std::uint64_t p = 0; p < 8 * n; ++p)
      if (mask[p / 8] >> (p % 8) & 1) {
        if (p >= pose_count) fail("pose bitmask has pose " + std::to_string(p) + " >= pose_count " + std::to_string(pose_count));
        poses.push_back(static_cast<std::uint32_t>(p));
      }
    if (poses.size() != M) fail("inconsistent sizes: pose bitmask holds " + std::to_string(poses.size()) + " poses, M = " + std::to_string(M));
  } else if (code == kPoseList) {
    r.Need(M, 1, "pose list");
    poses.resize(M);
    for (auto& p : poses) {
      p = static_cast<std::uint32_t>(r.GetVarint("pose"));
      if (p >= pose_count) fail("pose index " + std::to_string(p) + " >= pose_count " + std::to_string(pose_count));
    }
  } else {
    fail("unknown pose code " + std::to_string(code));
  }
  return poses;
}

// The error budget per value, sigma^2 = quant_error^2 / (2k + 1) per column (uniform rounding
// has variance step^2 / 12): a step s in G's column j moves row m by s * V_j (unit norm), so D
// values by s^2 / (12 D) each on average; a step s in V's column j moves each value by s * g_mj,
// on average s^2 * mean(g_j^2) / 12; a step s in the mean moves every value by s^2 / 12. The
// mean's share matters: with the width's step alone it took about 0.2 of a level, far finer than
// the error the budget allows, and a fifth of the file.
namespace {
double BudgetSigma(const CellBasis& b, double quant_error) { return quant_error / std::sqrt(2.0 * b.k() + 1.0); }
}  // namespace

double BudgetStepG(const CellBasis& b, double quant_error) {
  if (b.k() == 0) return 0.0;
  return BudgetSigma(b, quant_error) * std::sqrt(12.0 * b.dims());
}
double BudgetStepV(const CellBasis& b, double quant_error, std::size_t j) {
  if (b.k() == 0) return 0.0;
  const double ms = b.G.col(static_cast<Eigen::Index>(j)).cast<double>().squaredNorm() / b.rows();
  return ms > 0 ? BudgetSigma(b, quant_error) * std::sqrt(12.0 / ms) : 0.0;
}
double BudgetStepMean(const CellBasis& b, double quant_error) {
  return BudgetSigma(b, quant_error) * std::sqrt(12.0);
}

ArrayBits DefaultBits(ModelStorage s) {
  switch (s) {
    case ModelStorage::kF32: return {0, 0, 0};
    case ModelStorage::kQ16: return {16, 16, 16};
    case ModelStorage::kQ8: return {8, 8, 8};
  }
  return {};
}

void PutCellV2(ByteWriter& w, const ModelCell& c, std::uint32_t pose_count, const ArrayBits& bits,
               double quant_error) {
  const auto& b = c.basis;
  for (std::uint64_t v : {std::uint64_t{c.cell_id}, std::uint64_t(b.rows()), std::uint64_t(b.dims()),
                          std::uint64_t(b.k()), std::uint64_t(b.mean.size()), std::uint64_t(c.extra.size())})
    w.PutVarint(v);
  PutPoses(w, c.poses, pose_count);
  for (auto e : c.extra) w.PutVarint(ZigZag(e));
  std::function<double(std::size_t)> mean_step, v_step, g_step;
  if (quant_error > 0) mean_step = [&](std::size_t) { return BudgetStepMean(b, quant_error); };
  PutArray(w, b.mean.data(), b.mean.size(), 1, bits.mean, mean_step);
  if (quant_error > 0 && b.k() > 0) {
    g_step = [&](std::size_t) { return BudgetStepG(b, quant_error); };
    v_step = [&](std::size_t j) { return BudgetStepV(b, quant_error, j); };
  }
  PutArray(w, b.V.data(), static_cast<std::size_t>(b.V.rows()), static_cast<std::size_t>(b.V.cols()), bits.V,
           v_step);
  PutArray(w, b.G.data(), static_cast<std::size_t>(b.G.rows()), static_cast<std::size_t>(b.G.cols()), bits.G,
           g_step);
}

ModelCell GetCellV2(ByteReader& r, std::uint32_t pose_count, const std::string& name) {
  ModelCell c;
  c.cell_id = static_cast<std::uint32_t>(r.GetVarint("cell id"));
  const std::uint64_t M = r.GetVarint("M"), D = r.GetVarint("D"), k = r.GetVarint("k"),
                      nmean = r.GetVarint("mean count"), nextra = r.GetVarint("extra count");
  const std::string id = name + ": cell " + std::to_string(c.cell_id) + ": ";
  if (M < 1 || D < 1) throw Error(id + "M = " + std::to_string(M) + ", D = " + std::to_string(D) + ": both must be >= 1", Code::kDataLoss);
  if (k > D) throw Error(id + "inconsistent sizes: k = " + std::to_string(k) + " > D = " + std::to_string(D), Code::kDataLoss);
  if (k > M) throw Error(id + "inconsistent sizes: k = " + std::to_string(k) + " > M = " + std::to_string(M), Code::kDataLoss);
  if (nmean != 1 && nmean != D) throw Error(id + "inconsistent sizes: mean count " + std::to_string(nmean) + " is neither 1 nor D = " + std::to_string(D), Code::kDataLoss);
  // At least one byte per row code and per value of the mean, V and G (8-bit codes), so sizes
  // far beyond the bytes left are refused before anything is allocated.
  const std::uint64_t rem = r.remaining();
  const bool too_big = D * k > rem || M * k > rem || nextra > rem || nmean > rem;
  const std::uint64_t least = too_big ? rem + 1 : nextra + nmean + D * k + M * k;
  if (least > rem)
    throw Error(id + "inconsistent sizes: M = " + std::to_string(M) + ", D = " + std::to_string(D) +
                    ", k = " + std::to_string(k) + " need more bytes than the " + std::to_string(rem) + " left",
                Code::kDataLoss);
  c.poses = GetPoses(r, M, pose_count, id);
  c.extra.resize(nextra);
  for (auto& e : c.extra) e = UnZigZag(static_cast<std::uint32_t>(r.GetVarint("extra")));
  c.basis.mean.resize(nmean);
  GetArray(r, c.basis.mean.data(), nmean, 1, id, "mean");
  c.basis.V.resize(static_cast<Eigen::Index>(D), static_cast<Eigen::Index>(k));
  GetArray(r, c.basis.V.data(), D, k, id, "V");
  c.basis.G.resize(static_cast<Eigen::Index>(M), static_cast<Eigen::Index>(k));
  GetArray(r, c.basis.G.data(), M, k, id, "G");
  return c;
}

}  // namespace er::model_record
