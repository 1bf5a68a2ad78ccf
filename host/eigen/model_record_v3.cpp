// Version 3 cell records (docs/model-format.md, "Body, version 3"). What changed from v2, each
// measured on a default model (49 601 cells, D 48, k 3.2): the 9-byte float column header
// (offset, step, mode) becomes a u16 log-scale step code and one varint holding the offset as a
// count of steps plus the mode; the record header takes cell_id, D and extra_count from the
// previous record when they follow on; and the body is split into sections (records, column
// headers, mean codes, V codes, G codes) so zstd's entropy stage sees one kind of data at a time.
#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>

#include "host/eigen/column_codes.h"
#include "host/eigen/model_record.h"

namespace er::model_record {
namespace {

enum Section { kRecords = 0, kColumns = 1, kMeanCodes = 2, kVCodes = 3, kGCodes = 4 };
// Modes 2 and 3 are reserved. A third, "slope" mode (the difference from 2 c_(i-1) - c_(i-2))
// was measured and dropped: on the default model it made the file 1.1 % larger.
enum RecordFlag : std::uint64_t {
  kIdDelta = 1,      // zigzag(cell_id - previous cell_id - 1) follows; else cell_id = previous + 1
  kHasD = 2,         // D follows; else the previous record's D
  kHasExtra = 4,     // extra_count follows; else the previous record's
  kScalarMean = 8,   // mean_count = 1; else D
  kAllFlags = 15,
};

// 2^(i/16), i = 0..15, nearest doubles: the step grid's mantissas (exact powers of two do the rest).
constexpr double kFrac[16] = {1.0, 1.0442737824274138, 1.0905077326652577, 1.1387886347566916,
                              1.189207115002721, 1.241857812073484, 1.2968395546510096, 1.3542555469368927,
                              1.4142135623730951, 1.4768261459394993, 1.5422108254079407, 1.6104903319492543,
                              1.681792830507429, 1.7562521603732995, 1.8340080864093424, 1.9152065613971474};
constexpr std::int64_t kMaxOffset = std::int64_t{1} << 40;  // |offset code| limit (in steps)

std::uint64_t ZigZag64(std::int64_t v) { return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63); }
std::int64_t UnZigZag64(std::uint64_t v) { return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1); }

// Grid index of the smallest step >= s (ceil) or of the largest step <= s (floor); -1 when s
// lies below the grid (ceil: no step within 2^(1/16) of s), kV3MaxStepCode + 1 above it (ceil).
std::int64_t StepCodeCeil(double s) {
  if (!(s >= StepV3(0))) return -1;
  if (s > StepV3(kV3MaxStepCode)) return kV3MaxStepCode + 1;
  std::int64_t e = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(16 * std::log2(s))) + 2048, 0,
                                            kV3MaxStepCode);
  while (StepV3(static_cast<std::uint32_t>(e)) < s) ++e;
  while (e > 0 && StepV3(static_cast<std::uint32_t>(e - 1)) >= s) --e;
  return e;
}
std::int64_t StepCodeFloor(double s) {
  if (!(s >= StepV3(0))) return -1;
  if (s >= StepV3(kV3MaxStepCode)) return kV3MaxStepCode;
  const std::int64_t e = StepCodeCeil(s);
  return StepV3(static_cast<std::uint32_t>(e)) > s ? e - 1 : e;
}

// One column's header: step code, offset code and mode; nullopt-like `ok = false` when the
// column cannot go on the grid (the array is then written as float32).
struct Column {
  bool ok = false;
  std::uint32_t e = 0;
  std::int64_t offset = 0;
};

// The column's step: the width's (range / (2^bits - 2), rounded up to the grid so the codes
// fit) or the budget's (rounded down, so the budget still holds), whichever is larger. A
// constant column takes the step of its value's last mantissa bit, so it is stored exactly.
Column PlanColumn(const float* col, std::size_t rows, int bits, double budget) {
  Column c;
  if (!std::all_of(col, col + rows, [](float x) { return std::isfinite(x); })) return c;
  const double lo = *std::min_element(col, col + rows), hi = *std::max_element(col, col + rows);
  std::int64_t e;
  if (hi == lo) {
    if (lo == 0) return {true, 2048, 0};
    int x;
    std::frexp(lo, &x);  // |lo| = m 2^x, m in [0.5, 1): a float is a multiple of 2^(x - 24)
    e = 16 * static_cast<std::int64_t>(x - 24) + 2048;
  } else {
    const double levels = std::ldexp(1.0, bits) - 1;
    e = StepCodeCeil((hi - lo) / (levels - 1));
    if (budget > 0) e = std::max(e, StepCodeFloor(budget));
  }
  if (e < 0 || e > kV3MaxStepCode) return c;
  const double step = StepV3(static_cast<std::uint32_t>(e));
  const double off = std::round(lo / step);
  if (std::abs(off) >= static_cast<double>(kMaxOffset)) return c;
  return {true, static_cast<std::uint32_t>(e), static_cast<std::int64_t>(off)};
}

// u8 width goes to the records section; for 8 / 16 bits the column headers (u16 step code,
// varint zigzag(offset) << 2 | mode) go to the columns section and the codes, column-major as
// byte planes, to `codes`; for 0 the float32 values go to `codes`.
void PutArray(SectionsOut& out, Section codes_at, const float* data, std::size_t rows, std::size_t cols, int bits,
              const std::function<double(std::size_t)>& budget = {}) {
  ByteWriter rec(out.bytes[kRecords]), hdr(out.bytes[kColumns]), codes(out.bytes[codes_at]);
  std::vector<Column> plan(cols);
  if (bits != 0)
    for (std::size_t j = 0; j < cols; ++j) {
      plan[j] = PlanColumn(data + j * rows, rows, bits, budget ? budget(j) : 0.0);
      if (!plan[j].ok) bits = 0;  // off the grid (tiny, huge or non-finite): keep the floats
    }
  rec.Put<std::uint8_t>(static_cast<std::uint8_t>(bits));
  if (bits == 0) {
    codes.PutArray<float>(std::span<const float>(data, rows * cols));
    return;
  }
  const std::uint32_t levels = (1u << bits) - 1;
  std::vector<std::uint32_t> stored(rows * cols), code(rows);
  for (std::size_t j = 0; j < cols; ++j) {
    const float* col = data + j * rows;
    const double step = StepV3(plan[j].e);
    for (std::size_t i = 0; i < rows; ++i) {
      // round(x / step) - offset lies in [0, levels] by the choice of step (PlanColumn has
      // refused non-finite values); the clamp is a guard, not a rounding rule.
      const double c = std::round(col[i] / step) - static_cast<double>(plan[j].offset);
      code[i] = static_cast<std::uint32_t>(std::clamp(c, 0.0, static_cast<double>(levels)));
    }
    const ColumnMode mode = StoreColumn(code, bits, stored.data() + j * rows);
    hdr.Put<std::uint16_t>(static_cast<std::uint16_t>(plan[j].e));
    hdr.PutVarint(ZigZag64(plan[j].offset) << 2 | mode);
  }
  PutPlanes(codes, stored, bits);
}

void GetArray(SectionsIn& in, Section codes_at, float* data, std::uint64_t rows, std::uint64_t cols,
              const std::string& id, const char* what) {
  ByteReader& hdr = in.r[kColumns];
  ByteReader& codes = in.r[codes_at];
  const int bits = in.r[kRecords].Get<std::uint8_t>(what);
  if (bits != 0 && bits != 8 && bits != 16)
    throw Error(id + what + ": unknown code width " + std::to_string(bits) + " bits", Code::kDataLoss);
  if (bits == 0) {
    codes.GetArray(data, rows * cols, what);
    return;
  }
  hdr.Need(cols, 3, what);  // u16 step code and a varint of at least one byte per column
  std::vector<double> step(cols);
  std::vector<std::int64_t> offset(cols);
  std::vector<std::uint8_t> mode(cols);
  for (std::uint64_t j = 0; j < cols; ++j) {
    const std::uint32_t e = hdr.Get<std::uint16_t>(what);
    if (e > kV3MaxStepCode)
      throw Error(id + what + ": step code " + std::to_string(e) + " out of range (0.." + std::to_string(kV3MaxStepCode) + ")",
                  Code::kDataLoss);
    step[j] = StepV3(e);
    const std::uint64_t h = hdr.GetVarint(what, (ZigZag64(kMaxOffset - 1) << 2) | 3);
    mode[j] = static_cast<std::uint8_t>(h & 3);
    if (mode[j] > kDelta) throw Error(id + what + ": unknown column mode " + std::to_string(mode[j]), Code::kDataLoss);
    offset[j] = UnZigZag64(h >> 2);
  }
  const std::vector<std::uint32_t> c = GetColumnCodes(codes, rows, cols, bits, mode, what);
  for (std::uint64_t j = 0; j < cols; ++j)
    for (std::uint64_t i = 0; i < rows; ++i)
      // offset + c is an integer below 2^41, exact in double; one rounding, then one to float.
      data[j * rows + i] =
          static_cast<float>(static_cast<double>(offset[j] + static_cast<std::int64_t>(c[j * rows + i])) * step[j]);
}

}  // namespace

double StepV3(std::uint32_t e) { return std::ldexp(kFrac[e & 15], static_cast<int>(e >> 4) - 128); }

void PutCellV3(SectionsOut& out, PrevV3& prev, const ModelCell& c, std::uint32_t pose_count,
               const ArrayBits& bits, double quant_error) {
  const auto& b = c.basis;
  ByteWriter rec(out.bytes[kRecords]);
  const std::uint64_t D = static_cast<std::uint64_t>(b.dims()), nextra = c.extra.size();
  const std::int64_t id_delta = static_cast<std::int64_t>(c.cell_id) - prev.cell_id - 1;
  std::uint64_t flags = 0;
  if (id_delta != 0) flags |= kIdDelta;
  if (D != prev.D) flags |= kHasD;
  if (nextra != prev.extra_count) flags |= kHasExtra;
  if (b.mean.size() == 1) flags |= kScalarMean;
  rec.PutVarint(flags);
  if (flags & kIdDelta) rec.PutVarint(ZigZag64(id_delta));
  rec.PutVarint(static_cast<std::uint64_t>(b.rows()));
  if (flags & kHasD) rec.PutVarint(D);
  rec.PutVarint(static_cast<std::uint64_t>(b.k()));
  if (flags & kHasExtra) rec.PutVarint(nextra);
  PutPoses(rec, c.poses, pose_count);
  for (auto e : c.extra) rec.PutVarint(ZigZag(e));
  prev = {c.cell_id, D, nextra};
  std::function<double(std::size_t)> mean_step, v_step, g_step;
  if (quant_error > 0) mean_step = [&](std::size_t) { return BudgetStepMean(b, quant_error); };
  PutArray(out, kMeanCodes, b.mean.data(), b.mean.size(), 1, bits.mean, mean_step);
  if (quant_error > 0 && b.k() > 0) {
    g_step = [&](std::size_t) { return BudgetStepG(b, quant_error); };
    v_step = [&](std::size_t j) { return BudgetStepV(b, quant_error, j); };
  }
  PutArray(out, kVCodes, b.V.data(), static_cast<std::size_t>(b.V.rows()), static_cast<std::size_t>(b.V.cols()),
           bits.V, v_step);
  PutArray(out, kGCodes, b.G.data(), static_cast<std::size_t>(b.G.rows()), static_cast<std::size_t>(b.G.cols()),
           bits.G, g_step);
}

ModelCell GetCellV3(SectionsIn& in, PrevV3& prev, std::uint32_t pose_count, const std::string& name) {
  ByteReader& rec = in.r[kRecords];
  const std::uint64_t flags = rec.GetVarint("record flags");
  if (flags & ~std::uint64_t{kAllFlags}) rec.Fail("record flags", "unknown flags " + std::to_string(flags));
  const std::int64_t id_delta = flags & kIdDelta ? UnZigZag64(rec.GetVarint("cell id delta", ~std::uint64_t{0})) : 0;
  // prev.cell_id is in [-1, 2^32), so this sum cannot overflow for |delta| < 2^62; larger is corrupt.
  if (id_delta > (std::int64_t{1} << 33) || id_delta < -(std::int64_t{1} << 33))
    rec.Fail("cell id delta", "value " + std::to_string(id_delta) + " out of range");
  const std::int64_t cell_id = prev.cell_id + 1 + id_delta;
  if (cell_id < 0 || cell_id > 0xffffffffll) rec.Fail("cell id delta", "cell id " + std::to_string(cell_id) + " out of range");
  ModelCell c;
  c.cell_id = static_cast<std::uint32_t>(cell_id);
  const std::uint64_t M = rec.GetVarint("M");
  const std::uint64_t D = flags & kHasD ? rec.GetVarint("D") : prev.D;
  const std::uint64_t k = rec.GetVarint("k");
  const std::uint64_t nextra = flags & kHasExtra ? rec.GetVarint("extra count") : prev.extra_count;
  const std::uint64_t nmean = flags & kScalarMean ? 1 : D;
  const std::string id = name + ": cell " + std::to_string(c.cell_id) + ": ";
  if (M < 1 || D < 1) throw Error(id + "M = " + std::to_string(M) + ", D = " + std::to_string(D) + ": both must be >= 1", Code::kDataLoss);
  if (k > D) throw Error(id + "inconsistent sizes: k = " + std::to_string(k) + " > D = " + std::to_string(D), Code::kDataLoss);
  if (k > M) throw Error(id + "inconsistent sizes: k = " + std::to_string(k) + " > M = " + std::to_string(M), Code::kDataLoss);
  // At least one byte per value in each code section and per extra in the records section, so
  // sizes far beyond the bytes left are refused before anything is allocated.
  auto need = [&](std::uint64_t count, Section s, const char* what) {
    static const char* const kNames[kV3Sections] = {"records", "column headers", "mean codes", "V codes", "G codes"};
    if (count > in.r[s].remaining())
      throw Error(id + "inconsistent sizes: M = " + std::to_string(M) + ", D = " + std::to_string(D) + ", k = " +
                      std::to_string(k) + ": " + what + " needs more bytes than the " +
                      std::to_string(in.r[s].remaining()) + " left in section " + kNames[s],
                  Code::kDataLoss);
  };
  need(nextra, kRecords, "extra");
  need(nmean, kMeanCodes, "mean");
  need(D * k, kVCodes, "V");  // D, k < 2^32: no overflow
  need(M * k, kGCodes, "G");
  c.poses = GetPoses(rec, M, pose_count, id);
  c.extra.resize(nextra);
  for (auto& e : c.extra) e = UnZigZag(static_cast<std::uint32_t>(rec.GetVarint("extra")));
  prev = {cell_id, D, nextra};
  c.basis.mean.resize(nmean);
  GetArray(in, kMeanCodes, c.basis.mean.data(), nmean, 1, id, "mean");
  c.basis.V.resize(static_cast<Eigen::Index>(D), static_cast<Eigen::Index>(k));
  GetArray(in, kVCodes, c.basis.V.data(), D, k, id, "V");
  c.basis.G.resize(static_cast<Eigen::Index>(M), static_cast<Eigen::Index>(k));
  GetArray(in, kGCodes, c.basis.G.data(), M, k, id, "G");
  return c;
}

}  // namespace er::model_record
