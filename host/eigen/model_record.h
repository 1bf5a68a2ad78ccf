#pragma once
// Private to model_file.cpp: one cell record of the body, per file version (docs/model-format.md).
// Version 1 is only read; versions 2 and 3 are written and read (3 by default).
#include <cstdint>
#include <string>

#include "host/eigen/byte_io.h"
#include "host/eigen/model_file.h"

namespace er::model_record {

// Smallest record of each version, for the cell_count plausibility check.
constexpr std::uint64_t kMinBytesV1 = 6 * 4;
constexpr std::uint64_t kMinBytesV2 = 6 + 1 + 3;

// The v1 reader (fixed u32 fields, u32 pose list, float32 mean).
ModelCell GetCellV1(ByteReader& r, ModelStorage s, std::uint32_t pose_count, const std::string& name);

// Bits per code of the mean, V and G in a v2 record; 0 = 32-bit floats.
struct ArrayBits {
  int mean = 0, V = 0, G = 0;
};
ArrayBits DefaultBits(ModelStorage s);

// Shared by v2 and v3: the pose set (u8 code: runs, bitmask or varint list, shortest) and zigzag.
void PutPoses(ByteWriter& w, const std::vector<std::uint32_t>& poses, std::uint32_t pose_count);
std::vector<std::uint32_t> GetPoses(ByteReader& r, std::uint64_t M, std::uint32_t pose_count, const std::string& id);
inline std::uint32_t ZigZag(std::int32_t v) { return (static_cast<std::uint32_t>(v) << 1) ^ static_cast<std::uint32_t>(v >> 31); }
inline std::int32_t UnZigZag(std::uint32_t v) { return static_cast<std::int32_t>(v >> 1) ^ -static_cast<std::int32_t>(v & 1); }

// The coarsest steps the --quant-error budget allows for G's columns, V's column j and the mean
// (0: none). The budget E (RMS per synthesised value) is split evenly over the 2k + 1 quantised
// columns: G's k, V's k and the mean (sigma = E / sqrt(2k + 1)).
double BudgetStepG(const CellBasis& b, double quant_error);
double BudgetStepV(const CellBasis& b, double quant_error, std::size_t j);
double BudgetStepMean(const CellBasis& b, double quant_error);

// quant_error: ModelWriteOptions::quant_error (0 = steps from the code width alone).
void PutCellV2(ByteWriter& w, const ModelCell& c, std::uint32_t pose_count, const ArrayBits& bits,
               double quant_error = 0.0);
ModelCell GetCellV2(ByteReader& r, std::uint32_t pose_count, const std::string& name);

// Version 3: the body is kV3Sections sections (records, column headers, mean codes, V codes,
// G codes), each led by its varint length; a record's parts are read from every section in step.
constexpr int kV3Sections = 5;
constexpr std::uint64_t kMinBytesV3 = 3 + 1 + 3;  // flags, M, k; pose code; three widths
// Fields a v3 record may take from the previous record.
struct PrevV3 {
  std::int64_t cell_id = -1;
  std::uint64_t D = 0, extra_count = 0;
};
struct SectionsOut {
  std::vector<std::uint8_t> bytes[kV3Sections];
};
struct SectionsIn {
  std::vector<ByteReader> r;  // kV3Sections readers
};
// Step of a v3 step code e (0..kV3MaxStepCode): 2^((e - 2048) / 16), exactly as the table in
// model_record_v3.cpp computes it (shared by writer and reader, so no libm rounding enters).
constexpr std::uint32_t kV3MaxStepCode = 4095;
double StepV3(std::uint32_t e);
void PutCellV3(SectionsOut& out, PrevV3& prev, const ModelCell& c, std::uint32_t pose_count,
               const ArrayBits& bits, double quant_error = 0.0);
ModelCell GetCellV3(SectionsIn& in, PrevV3& prev, std::uint32_t pose_count, const std::string& name);

}  // namespace er::model_record
