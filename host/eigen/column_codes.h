#pragma once
// The codes of a quantised array (body versions 2 and 3, docs/model-format.md): per column plain
// or delta along the rows, whichever the size estimate favours, then every code column-major as
// byte planes (all low bytes, then for 16 bits all high bytes). Only the column headers differ
// between the versions; they stay in model_record_v2.cpp / _v3.cpp.
#include <cstdint>
#include <vector>

#include "host/eigen/byte_io.h"

namespace er::model_record {

enum ColumnMode : std::uint8_t { kPlain = 0, kDelta = 1 };

// Chooses column `code`'s mode and writes what is stored for it to `stored` (rows values).
ColumnMode StoreColumn(const std::vector<std::uint32_t>& code, int bits, std::uint32_t* stored);
// Appends `stored` (every column's stored values, column-major) as byte planes.
void PutPlanes(ByteWriter& w, const std::vector<std::uint32_t>& stored, int bits);
// Reads rows x cols codes of `bits` bits as byte planes and undoes each column's mode (every
// mode[j] already checked <= kDelta): the codes, column-major.
std::vector<std::uint32_t> GetColumnCodes(ByteReader& r, std::uint64_t rows, std::uint64_t cols, int bits,
                                          const std::vector<std::uint8_t>& mode, const char* what);

}  // namespace er::model_record
