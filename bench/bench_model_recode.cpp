// bench_model_recode MODEL.etex: the model (best an f32 one) re-encoded in every storage mode of
// the current writer, with each mode's bytes and the mean |R' - R| its quantisation adds to the
// synthesised cell values (R = G V^T + mean of the file as read; 0..255 scale). A model-format
// experiment without re-running the cell stage.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "host/eigen/model_file.h"

namespace {

int Run(const char* path) {
  const er::Model m = er::ReadModel(path);
  double values = 0;
  for (const auto& c : m.cells) values += double(c.basis.rows()) * c.basis.dims();
  struct Mode { const char* name; const char* quant; int mean_bits, v_bits, g_bits; double quant_error = 0; };
  const Mode modes[] = {{"f32z", "f32z", -1, -1, -1}, {"q16", "q16", -1, -1, -1}, {"q8", "q8", -1, -1, -1},
                        {"q8 mean16", "q8", 16, -1, -1}, {"q8 G16", "q8", -1, -1, 16},
                        {"q8 mean16 G16", "q8", 16, -1, 16}, {"q8 qe0.25", "q8", -1, -1, -1, 0.25},
                        {"q8 qe0.5", "q8", -1, -1, -1, 0.5}, {"q8 qe1", "q8", -1, -1, -1, 1.0},
                        {"q16 qe0.5", "q16", -1, -1, -1, 0.5}};
  std::printf("{\"input\": \"%s\", \"input_bytes\": %zu, \"cells\": %zu, \"values\": %.0f, \"modes\": [",
              path, static_cast<std::size_t>(std::filesystem::file_size(path)), m.cells.size(), values);
  bool first = true;
  for (const Mode& mode : modes) {
    er::ModelWriteOptions o;
    o.encoding = er::ParseModelEncoding(mode.quant);
    o.mean_bits = mode.mean_bits;
    o.v_bits = mode.v_bits;
    o.g_bits = mode.g_bits;
    o.quant_error = mode.quant_error;
    const std::vector<std::uint8_t> bytes = er::EncodeModel(m, o);
    const er::Model r = er::DecodeModel(bytes, "recoded");
    double abs = 0;
    for (std::size_t i = 0; i < m.cells.size(); ++i)
      abs += (er::Synthesize(m.cells[i].basis) - er::Synthesize(r.cells[i].basis)).cwiseAbs().sum();
    std::printf("%s{\"mode\": \"%s\", \"bytes\": %zu, \"added_abs_error\": %.4f}", first ? "" : ", ", mode.name,
                bytes.size(), abs / values);
    first = false;
  }
  std::printf("]}\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string arg = argc == 2 ? argv[1] : "";
  if (arg == "--help" || arg == "-h") {
    std::printf("usage: bench_model_recode MODEL.etex\n");
    return 0;
  }
  if (argc != 2 || arg.empty() || arg[0] == '-') {
    std::fprintf(stderr, "usage: bench_model_recode MODEL.etex\n");
    return 2;
  }
  try {
    return Run(argv[1]);
  } catch (const std::exception& e) {  // a bad model file: its message, not an abort
    std::fprintf(stderr, "bench_model_recode: %s\n", e.what());
    return 1;
  }
}
