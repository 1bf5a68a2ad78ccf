#include "host/eigen/column_codes.h"

#include <bit>
#include <cmath>

#include "host/eigen/model_record.h"

namespace er::model_record {
namespace {

// Signed difference of two codes wrapped to `bits`, zigzagged: again a `bits`-bit code.
std::uint32_t WrapDelta(std::uint32_t c, std::uint32_t prev, int bits) {
  const std::uint32_t mask = (1u << bits) - 1;
  std::int32_t d = static_cast<std::int32_t>((c - prev) & mask);
  if (d >= (1 << (bits - 1))) d -= 1 << bits;
  return ZigZag(d);
}

}  // namespace

ColumnMode StoreColumn(const std::vector<std::uint32_t>& code, int bits, std::uint32_t* stored) {
  const std::size_t rows = code.size();
  // Cost estimate: bits of the stored values around their typical size (what Huffman sees).
  double plain = 0, delta = 0, mean = 0;
  for (auto c : code) mean += c;
  mean = std::round(mean / static_cast<double>(rows));
  for (std::size_t i = 0; i < rows; ++i) {
    plain += std::bit_width(ZigZag(static_cast<std::int32_t>(code[i] - mean)));
    delta += std::bit_width(WrapDelta(code[i], i ? code[i - 1] : 0, bits));
  }
  const ColumnMode mode = delta < plain ? kDelta : kPlain;
  for (std::size_t i = 0; i < rows; ++i)
    stored[i] = mode == kDelta ? WrapDelta(code[i], i ? code[i - 1] : 0, bits) : code[i];
  return mode;
}

void PutPlanes(ByteWriter& w, const std::vector<std::uint32_t>& stored, int bits) {
  for (int plane = 0; plane < bits / 8; ++plane)
    for (auto v : stored) w.Put<std::uint8_t>(static_cast<std::uint8_t>(v >> (8 * plane)));
}

std::vector<std::uint32_t> GetColumnCodes(ByteReader& r, std::uint64_t rows, std::uint64_t cols, int bits,
                                          const std::vector<std::uint8_t>& mode, const char* what) {
  const int bytes = bits / 8;
  // Sizes below 2^32 each: rows * cols fits 64 bits, and Need divides rather than multiplies.
  r.Need(rows * cols, bytes, what);
  std::vector<std::uint8_t> planes(rows * cols * bytes);
  r.GetArray(planes.data(), planes.size(), what);
  std::vector<std::uint32_t> out(rows * cols);
  const std::uint32_t mask = (1u << bits) - 1;
  for (std::uint64_t j = 0; j < cols; ++j) {
    std::uint32_t c = 0;
    for (std::uint64_t i = 0; i < rows; ++i) {
      const std::uint64_t at = j * rows + i;
      std::uint32_t v = planes[at];
      if (bytes == 2) v |= static_cast<std::uint32_t>(planes[rows * cols + at]) << 8;
      c = mode[j] == kDelta ? (c + static_cast<std::uint32_t>(UnZigZag(v))) & mask : v;
      out[at] = c;
    }
  }
  return out;
}

}  // namespace er::model_record
