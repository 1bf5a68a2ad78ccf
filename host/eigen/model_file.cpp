#include "host/eigen/model_file.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <zstd.h>

#include "common/atomic_file.h"
#include "common/crc32c.h"
#include "host/eigen/byte_io.h"
#include "host/eigen/model_record.h"

namespace er {
namespace {

void CheckCell(const ModelCell& c, std::uint32_t pose_count) {
  const std::string id = "cell " + std::to_string(c.cell_id) + ": ";
  const auto& b = c.basis;
  if (b.rows() < 1 || b.dims() < 1) throw Error(id + "empty V or G");
  if (b.V.cols() != b.G.cols()) throw Error(id + "V and G have different k");
  if (b.k() > b.dims() || b.k() > b.rows()) throw Error(id + "k exceeds min(M, D)");
  if (static_cast<int>(c.poses.size()) != b.rows()) throw Error(id + "poses do not match G's rows");
  if (b.mean.size() != 1 && static_cast<int>(b.mean.size()) != b.dims())
    throw Error(id + "mean must have 1 or D values");
  for (auto p : c.poses)
    if (p >= pose_count) throw Error(id + "pose " + std::to_string(p) + " >= pose_count");
}

[[noreturn]] void Fail(const std::string& name, const std::string& what) {
  throw Error(name + ": " + what, Code::kDataLoss);
}

template <typename T>
T At(std::span<const std::uint8_t> b, std::size_t off) {
  T v;
  std::memcpy(&v, b.data() + off, sizeof(T));
  return v;
}

constexpr const char* kSectionNames[model_record::kV3Sections] = {"records", "column headers", "mean codes",
                                                                  "V codes", "G codes"};

// v3: the section lengths, then every record read from the sections in step; each section must
// be used up exactly.
void DecodeBodyV3(std::span<const std::uint8_t> body, std::uint32_t cell_count, std::uint32_t pose_count,
                  const std::string& name, Model& model) {
  ByteReader head(body, name);
  std::uint64_t len[model_record::kV3Sections], total = 0;
  for (int s = 0; s < model_record::kV3Sections; ++s) {
    len[s] = head.GetVarint("section length", body.size());
    total += len[s];
  }
  if (total != head.remaining())
    Fail(name, "inconsistent sizes: sections hold " + std::to_string(total) + " bytes, the body has " +
                   std::to_string(head.remaining()) + " after their lengths");
  model_record::SectionsIn in;
  std::size_t at = head.position();
  for (int s = 0; s < model_record::kV3Sections; ++s) {
    in.r.emplace_back(body.subspan(at, len[s]), name + ": section " + kSectionNames[s]);
    at += len[s];
  }
  if (cell_count > len[0] / model_record::kMinBytesV3)
    Fail(name, "inconsistent sizes: " + std::to_string(cell_count) + " cells cannot fit in " + std::to_string(len[0]) +
                   " record bytes");
  model.cells.reserve(cell_count);
  model_record::PrevV3 prev;
  for (std::uint32_t i = 0; i < cell_count; ++i) model.cells.push_back(model_record::GetCellV3(in, prev, pose_count, name));
  for (int s = 0; s < model_record::kV3Sections; ++s)
    if (in.r[s].remaining() != 0)
      Fail(name, std::string("inconsistent sizes: ") + std::to_string(in.r[s].remaining()) + " bytes after the last cell in section " +
                     kSectionNames[s]);
}

}  // namespace

ModelEncoding ParseModelEncoding(const std::string& name) {
  if (name == "f32") return {ModelStorage::kF32, false};
  if (name == "f32z") return {ModelStorage::kF32, true};
  if (name == "q16") return {ModelStorage::kQ16, true};
  if (name == "q8") return {ModelStorage::kQ8, true};
  throw Error("quantisation '" + name + "': expected f32, f32z, q16 or q8");
}

std::string ModelEncodingName(const ModelEncoding& e) {
  switch (e.storage) {
    case ModelStorage::kF32: return e.zstd ? "f32z" : "f32";
    case ModelStorage::kQ16: return e.zstd ? "q16" : "q16-raw";
    case ModelStorage::kQ8: return e.zstd ? "q8" : "q8-raw";
  }
  return "?";
}

Status ModelWriteOptions::Check() const {
  for (int bits : {mean_bits, v_bits, g_bits})
    if (bits != -1 && bits != 0 && bits != 8 && bits != 16)
      return {Code::kInvalidArgument, "array bits " + std::to_string(bits) + ": expected -1, 0, 8 or 16"};
  if (!(quant_error >= 0.0 && quant_error < 64.0))
    return {Code::kInvalidArgument, "quant_error: expected 0 <= value < 64"};
  if (version != 2 && version != 3)
    return {Code::kInvalidArgument, "version " + std::to_string(version) + ": expected 2 or 3"};
  if (zstd_level < 1 || zstd_level > ZSTD_maxCLevel())
    return {Code::kInvalidArgument, "zstd_level " + std::to_string(zstd_level) + ": expected 1.." +
                                        std::to_string(ZSTD_maxCLevel())};
  return Status::Ok();
}

std::vector<std::uint8_t> EncodeModel(const Model& model, const ModelWriteOptions& options) {
  ThrowIfError(options.Check());
  if (!model.meta.is_object()) throw Error("model meta must be a JSON object");
  const ModelStorage s = options.encoding.storage;
  model_record::ArrayBits bits = model_record::DefaultBits(s);
  if (options.mean_bits >= 0) bits.mean = options.mean_bits;
  if (options.v_bits >= 0) bits.V = options.v_bits;
  if (options.g_bits >= 0) bits.G = options.g_bits;
  std::vector<std::uint8_t> body;
  ByteWriter bw(body);
  if (options.version == 2) {
    for (const ModelCell& c : model.cells) {
      CheckCell(c, model.pose_count);
      model_record::PutCellV2(bw, c, model.pose_count, bits, options.quant_error);
    }
  } else {
    model_record::SectionsOut sections;
    model_record::PrevV3 prev;
    for (const ModelCell& c : model.cells) {
      CheckCell(c, model.pose_count);
      model_record::PutCellV3(sections, prev, c, model.pose_count, bits, options.quant_error);
    }
    for (const auto& s : sections.bytes) bw.PutVarint(s.size());
    for (const auto& s : sections.bytes) bw.PutArray<std::uint8_t>(s);
  }
  const std::uint64_t raw_len = body.size();
  if (options.encoding.zstd) {
    std::vector<std::uint8_t> z(ZSTD_compressBound(body.size()));
    const std::size_t n = ZSTD_compress(z.data(), z.size(), body.data(), body.size(), options.zstd_level);
    if (ZSTD_isError(n)) throw Error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n), Code::kIo);
    z.resize(n);
    body.swap(z);
  }
  const std::string meta = model.meta.dump();

  std::vector<std::uint8_t> out;
  out.reserve(kModelHeaderSize + meta.size() + body.size());
  ByteWriter w(out);
  w.PutArray<char>(std::span<const char>(kModelMagic, 8));
  w.Put<std::uint16_t>(static_cast<std::uint16_t>(options.version));
  w.Put<std::uint16_t>(options.encoding.zstd ? kModelFlagZstd : 0);
  w.Put<std::uint32_t>(kModelHeaderSize);
  w.Put<std::uint8_t>(static_cast<std::uint8_t>(s));
  for (int i = 0; i < 3; ++i) w.Put<std::uint8_t>(0);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(model.cells.size()));
  w.Put<std::uint32_t>(model.pose_count);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(meta.size()));
  w.Put<std::uint64_t>(body.size());
  w.Put<std::uint64_t>(raw_len);
  w.Put<std::uint64_t>(kModelHeaderSize + meta.size() + body.size());
  const std::size_t crc_at = out.size();
  w.Put<std::uint32_t>(0);
  w.Put<std::uint32_t>(0);
  w.PutArray<char>(meta);
  w.PutArray<std::uint8_t>(body);
  const std::uint32_t crc = Crc32c(0, out.data() + kModelHeaderSize, out.size() - kModelHeaderSize);
  std::memcpy(out.data() + crc_at, &crc, 4);
  const std::uint32_t hcrc = Crc32c(0, out.data(), 60);
  std::memcpy(out.data() + 60, &hcrc, 4);
  return out;
}

void WriteModel(const std::string& path, const Model& model, const ModelWriteOptions& options) {
  const std::vector<std::uint8_t> bytes = EncodeModel(model, options);
  const Status st = WriteFileAtomic(path, bytes);
  if (!st.ok()) throw Error(st);
}

Model DecodeModel(std::span<const std::uint8_t> b, const std::string& name,
                  const ModelReadOptions& options) {
  if (b.size() < 8) Fail(name, "truncated header: " + std::to_string(b.size()) + " bytes, a model header is 64");
  if (std::memcmp(b.data(), kModelMagic, 8) != 0) Fail(name, "bad magic: not an ETEXMDL1 model file");
  if (b.size() < 10) Fail(name, "truncated header: " + std::to_string(b.size()) + " bytes, a model header is 64");
  const auto version = At<std::uint16_t>(b, 8);
  if (version < 1 || version > kModelVersion)
    Fail(name, "unknown version " + std::to_string(version) + " (this reader knows 1 to " + std::to_string(kModelVersion) + ")");
  if (b.size() < kModelHeaderSize)
    Fail(name, "truncated header: " + std::to_string(b.size()) + " bytes, a model header is 64");
  if (At<std::uint32_t>(b, 60) != Crc32c(0, b.data(), 60)) Fail(name, "header CRC mismatch");
  const auto flags = At<std::uint16_t>(b, 10);
  const auto header_len = At<std::uint32_t>(b, 12);
  const auto storage = At<std::uint8_t>(b, 16);
  const auto cell_count = At<std::uint32_t>(b, 20);
  const auto pose_count = At<std::uint32_t>(b, 24);
  const std::uint64_t meta_len = At<std::uint32_t>(b, 28);
  const auto body_len = At<std::uint64_t>(b, 32);
  const auto raw_len = At<std::uint64_t>(b, 40);
  const auto file_len = At<std::uint64_t>(b, 48);
  const auto crc = At<std::uint32_t>(b, 56);
  if (header_len != kModelHeaderSize) Fail(name, "header length " + std::to_string(header_len) + ", expected 64");
  if ((flags & ~kModelFlagZstd) != 0) Fail(name, "unknown flags 0x" + std::to_string(flags));
  if (storage > static_cast<std::uint8_t>(ModelStorage::kQ8)) Fail(name, "unknown storage mode " + std::to_string(storage));
  if (body_len > file_len || file_len - body_len != kModelHeaderSize + meta_len)
    Fail(name, "inconsistent sizes: file_len " + std::to_string(file_len) + " != 64 + meta " +
                   std::to_string(meta_len) + " + body " + std::to_string(body_len));
  if (b.size() < file_len)
    Fail(name, "truncated body: " + std::to_string(b.size()) + " bytes, header says " + std::to_string(file_len));
  if (b.size() > file_len)
    Fail(name, "trailing bytes: " + std::to_string(b.size()) + " bytes, header says " + std::to_string(file_len));
  if (crc != Crc32c(0, b.data() + kModelHeaderSize, file_len - kModelHeaderSize))
    Fail(name, "CRC mismatch: the meta or body is corrupt");

  Model model;
  model.pose_count = pose_count;
  model.encoding = {static_cast<ModelStorage>(storage), (flags & kModelFlagZstd) != 0};
  const auto* meta_p = reinterpret_cast<const char*>(b.data() + kModelHeaderSize);
  model.meta = nlohmann::json::parse(meta_p, meta_p + meta_len, nullptr, false);
  if (model.meta.is_discarded() || !model.meta.is_object()) Fail(name, "meta is not a JSON object");

  std::span<const std::uint8_t> body = b.subspan(kModelHeaderSize + meta_len, body_len);
  std::vector<std::uint8_t> raw;
  if (model.encoding.zstd) {
    if (raw_len > options.max_raw_body_bytes)
      Fail(name, "inconsistent sizes: raw body of " + std::to_string(raw_len) + " bytes exceeds the limit");
    const unsigned long long claimed = ZSTD_getFrameContentSize(body.data(), body.size());
    if (claimed == ZSTD_CONTENTSIZE_ERROR || claimed == ZSTD_CONTENTSIZE_UNKNOWN)
      Fail(name, "zstd failure: body is not a zstd frame with a known size");
    if (claimed != raw_len)
      Fail(name, "inconsistent sizes: zstd frame holds " + std::to_string(claimed) + " bytes, header says " + std::to_string(raw_len));
    raw.resize(raw_len);
    const std::size_t n = ZSTD_decompress(raw.data(), raw.size(), body.data(), body.size());
    if (ZSTD_isError(n)) Fail(name, std::string("zstd failure: ") + ZSTD_getErrorName(n));
    if (n != raw_len) Fail(name, "zstd failure: decompressed " + std::to_string(n) + " bytes, expected " + std::to_string(raw_len));
    body = raw;
  } else if (raw_len != body_len) {
    Fail(name, "inconsistent sizes: uncompressed body of " + std::to_string(body_len) + " bytes but raw_body_len " + std::to_string(raw_len));
  }

  if (version == 3) {
    DecodeBodyV3(body, cell_count, pose_count, name, model);
    return model;
  }
  const std::uint64_t min_record = version == 1 ? model_record::kMinBytesV1 : model_record::kMinBytesV2;
  if (cell_count > body.size() / min_record)
    Fail(name, "inconsistent sizes: " + std::to_string(cell_count) + " cells cannot fit in " + std::to_string(body.size()) + " body bytes");
  ByteReader r(body, name);
  model.cells.reserve(cell_count);
  for (std::uint32_t i = 0; i < cell_count; ++i)
    model.cells.push_back(version == 1 ? model_record::GetCellV1(r, model.encoding.storage, pose_count, name)
                                       : model_record::GetCellV2(r, pose_count, name));
  if (r.remaining() != 0) Fail(name, "inconsistent sizes: " + std::to_string(r.remaining()) + " bytes after the last cell");
  return model;
}

Model ReadModel(const std::string& path, const ModelReadOptions& options) {
  std::string bytes;
  const Status st = ReadFile(path, bytes);
  if (!st.ok()) throw Error(st);
  return DecodeModel(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()),
                     path, options);
}

}  // namespace er
