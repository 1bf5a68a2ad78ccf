#pragma once
// CRC32C (Castagnoli). Written here because Debian 12 packages no CRC32C library (boost::crc is
// table-driven and an order of magnitude slower than the SSE4.2 / ARMv8 CRC instructions used here).
#include <cstddef>
#include <cstdint>

namespace er {

// Continues a CRC: crc = Crc32c(Crc32c(0, a, na), b, nb) equals the CRC of a followed by b.
std::uint32_t Crc32c(std::uint32_t crc, const void* data, std::size_t size);

}  // namespace er
