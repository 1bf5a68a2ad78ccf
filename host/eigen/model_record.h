#pragma once
// Private to model_file.cpp: one cell record of the body, per file version (docs/model-format.md).
// Version 1 is only read; version 2 is written and read.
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

// quant_error: ModelWriteOptions::quant_error (0 = steps from the code width alone).
void PutCellV2(ByteWriter& w, const ModelCell& c, std::uint32_t pose_count, const ArrayBits& bits,
               double quant_error = 0.0);
ModelCell GetCellV2(ByteReader& r, std::uint32_t pose_count, const std::string& name);

}  // namespace er::model_record
