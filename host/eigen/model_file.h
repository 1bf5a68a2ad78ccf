#pragma once
// The compressed-model file (".etex"): every cell's eigenspace plus the metadata later stages
// need. Layout (all integers little-endian; docs/model-format.md is the same text, longer):
//
//   header, 64 bytes
//     0  magic "ETEXMDL1" (8 bytes)      8  u16 version (3; 1 and 2 are still read)   10 u16 flags (bit 0: body zstd)
//     12 u32 header_len (64)             16 u8 storage (0 f32, 1 q16, 2 q8)   17 u8[3] reserved 0
//     20 u32 cell_count                  24 u32 pose_count (poses of the capture, not per cell)
//     28 u32 meta_len                    32 u64 body_len (bytes stored after the meta)
//     40 u64 raw_body_len (body bytes after zstd decompression; = body_len when not compressed)
//     48 u64 file_len (= header_len + meta_len + body_len)
//     56 u32 crc32c of bytes [header_len, file_len)    60 u32 crc32c of header bytes [0, 60)
//   meta: meta_len bytes of UTF-8 JSON (an object; the model's generic metadata)
//   body: cell_count cell records back to back (zstd-compressed as one frame when flags bit 0).
//   v2 record: varints cell_id, M, D, k, mean_count (1 or D), extra_count; poses (u8 code:
//     0 runs of consecutive poses, 1 bitmask over pose_count, 2 varint list); zigzag varint
//     extra; then the arrays mean (mean_count x 1), V (D x k), G (M x k), each: u8 bits (0 =
//     float32, 8, 16), and for 8/16 per column (f32 offset, f32 step, u8 mode 0 plain / 1 delta
//     along the rows) then the codes column-major as byte planes; value = offset + step * code.
//   v3 body: 5 varint section lengths, then the sections: records (varint flags [id delta, D
//     follows, extra_count follows, scalar mean], [zigzag cell_id - prev - 1], M, [D], k,
//     [extra_count], poses, extra, u8 width of mean, V, G), column headers (u16 step code e:
//     step = 2^((e - 2048) / 16); varint zigzag(offset) << 2 | mode; value = (offset + code) *
//     step), then the mean, V and G codes (byte planes, or float32 for width 0).
//   v1 record (read only): u32 cell_id, M, D, k, mean_count, extra_count, u32 poses[M],
//     i32 extra[], f32 mean[], V then G as float32 or k (f32 offset, f32 step) + u16/u8 codes.
// A reader checks every count against the bytes that are left before it allocates anything.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/status.h"
#include "host/eigen/cell_eigen.h"

namespace er {

constexpr char kModelMagic[8] = {'E', 'T', 'E', 'X', 'M', 'D', 'L', '1'};
constexpr std::uint16_t kModelVersion = 3;  // written by default; versions 1, 2 and 3 are read
constexpr std::size_t kModelHeaderSize = 64;
constexpr std::uint16_t kModelFlagZstd = 1;

// How V and G are stored; the CLI's --quant.
enum class ModelStorage : std::uint8_t {
  kF32 = 0,  // float32, as the paper
  kQ16 = 1,  // 16-bit codes with a per-vector offset and step
  kQ8 = 2,   // 8-bit codes with a per-vector offset and step
};

// A --quant value: the storage plus whether the body is zstd-compressed.
struct ModelEncoding {
  ModelStorage storage = ModelStorage::kQ16;
  bool zstd = true;
};
// "f32" | "f32z" | "q16" | "q8" (the quantised modes always use zstd); throws er::Error otherwise.
ModelEncoding ParseModelEncoding(const std::string& name);
std::string ModelEncodingName(const ModelEncoding& e);

struct ModelCell {
  std::uint32_t cell_id = 0;
  std::vector<std::uint32_t> poses;  // M pose indices: row m of G is pose poses[m]
  CellBasis basis;                   // mean, V, G
  std::vector<std::int32_t> extra;   // optional per-cell integers for later stages (layout ids)
};

struct Model {
  nlohmann::json meta = nlohmann::json::object();  // cell layout, pose angles, light id, ...
  std::uint32_t pose_count = 0;
  std::vector<ModelCell> cells;
  ModelEncoding encoding;  // filled in by the reader: how the file was stored
};

struct ModelWriteOptions {
  // Storage of V and G, and whether the body goes through zstd.
  ModelEncoding encoding;
  // zstd level (1..22). On the default capture's model (v3 q8 body, 19.6 MB raw) level 19 gives
  // 8.04 MB against level 9's 8.68 (-7.4 %), but etex compress's write takes 20-30 s against
  // 1.8 s; 22 and --long buy < 0.1 %. (On bench_eigen's synthetic cells the levels differ by
  // 0.3 % only.) 9 is the fast choice.
  int zstd_level = 19;
  // Code width of the mean, V and G in bits: -1 = the storage's (f32: float32, q16: 16, q8: 8),
  // else 0 (float32), 8 or 16; a file may mix them (each array records its own width).
  int mean_bits = -1;
  int v_bits = -1;
  int g_bits = -1;
  // Quantised storage only: RMS error per synthesised value (0..255) that quantising a cell's V
  // and G may add, split evenly over its 2k columns; a column's step is the larger of this
  // budget's and its code width's (range / levels), so low-variance dimensions get fewer
  // distinct codes and zstd fewer bits. 0 = the code width alone. Readers need no change.
  double quant_error = 0.0;
  // Body layout to write: 3 (default, smallest) or 2 (for readers built before version 3).
  int version = kModelVersion;

  Status Check() const;
};

struct ModelReadOptions {
  // Refuses a body that claims to decompress to more than this (a hostile raw_body_len).
  std::uint64_t max_raw_body_bytes = 16ull << 30;
};

// The whole file in memory. Throws er::Error on a model that cannot be written (k > D, poses out
// of range, mean of the wrong length) or on bad options.
std::vector<std::uint8_t> EncodeModel(const Model& model, const ModelWriteOptions& options);
// Atomically (temp file, fsync, rename).
void WriteModel(const std::string& path, const Model& model, const ModelWriteOptions& options);

// Parses and checks; every problem is an er::Error (code kDataLoss) starting with `name: `.
Model DecodeModel(std::span<const std::uint8_t> bytes, const std::string& name,
                  const ModelReadOptions& options = {});
Model ReadModel(const std::string& path, const ModelReadOptions& options = {});

}  // namespace er
