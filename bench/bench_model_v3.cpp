// bench_model_v3 MODEL.etex [--quant q8] [--quant-error 0.3] [--zstd-level 9]: the model as read
// re-encoded with body layout 2 and 3 (same options), with each one's bytes, its raw body and,
// for v3, the raw and separately zstd-compressed size of each section; the largest deviation of
// the v3 values from the values read (in units of the documented bound, <= 1 expected), and the
// mean |R' - R| each adds to the synthesised cell values (0..255).
#include <zstd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <CLI/CLI.hpp>

#include "host/eigen/byte_io.h"
#include "host/eigen/model_file.h"

namespace {

double AddedAbs(const er::Model& a, const er::Model& b, double values) {
  double abs = 0;
  for (std::size_t i = 0; i < a.cells.size(); ++i)
    abs += (er::Synthesize(a.cells[i].basis) - er::Synthesize(b.cells[i].basis)).cwiseAbs().sum();
  return abs / values;
}

std::vector<std::uint8_t> RawBody(const std::vector<std::uint8_t>& file) {
  std::uint32_t meta_len;
  std::uint64_t body_len, raw_len;
  std::memcpy(&meta_len, file.data() + 28, 4);
  std::memcpy(&body_len, file.data() + 32, 8);
  std::memcpy(&raw_len, file.data() + 40, 8);
  std::vector<std::uint8_t> raw(raw_len);
  ZSTD_decompress(raw.data(), raw.size(), file.data() + 64 + meta_len, body_len);
  return raw;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("v2 against v3 body layout on one model");
  std::string path, quant = "q8";
  double quant_error = 0.3;
  int level = er::ModelWriteOptions{}.zstd_level;
  app.add_option("model", path)->required();
  app.add_option("--quant", quant);
  app.add_option("--quant-error", quant_error);
  app.add_option("--zstd-level", level);
  CLI11_PARSE(app, argc, argv);
  const er::Model m = er::ReadModel(path);
  double values = 0;
  for (const auto& c : m.cells) values += double(c.basis.rows()) * c.basis.dims();
  std::printf("{\"input\": \"%s\", \"cells\": %zu, \"quant\": \"%s\", \"quant_error\": %g, \"zstd_level\": %d", path.c_str(),
              m.cells.size(), quant.c_str(), quant_error, level);
  er::Model decoded[2];
  for (int version : {2, 3}) {
    er::ModelWriteOptions o;
    o.encoding = er::ParseModelEncoding(quant);
    o.quant_error = quant_error;
    o.zstd_level = level;
    o.version = version;
    const std::vector<std::uint8_t> bytes = er::EncodeModel(m, o);
    const std::vector<std::uint8_t> raw = RawBody(bytes);
    er::Model& r = decoded[version - 2];
    r = er::DecodeModel(bytes, "recoded");
    std::printf(", \"v%d\": {\"bytes\": %zu, \"raw_body\": %zu, \"added_abs_error\": %.4f", version, bytes.size(),
                raw.size(), AddedAbs(m, r, values));
    if (version == 3) {
      er::ByteReader h(raw, "raw");
      std::uint64_t len[5];
      for (auto& l : len) l = h.GetVarint("len");
      std::size_t at = h.position();
      const char* names[5] = {"records", "columns", "mean", "V", "G"};
      std::printf(", \"sections\": {");
      for (int s = 0; s < 5; ++s) {
        std::vector<std::uint8_t> z(ZSTD_compressBound(len[s]));
        const std::size_t n = ZSTD_compress(z.data(), z.size(), raw.data() + at, len[s], level);
        std::printf("%s\"%s\": [%llu, %zu]", s ? ", " : "", names[s], static_cast<unsigned long long>(len[s]), n);
        at += len[s];
      }
      std::printf("}");
    }
    std::printf("}");
  }
  std::printf("}\n");
  return 0;
}
