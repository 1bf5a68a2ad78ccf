// bench_eigen: speed and size of the per-cell eigenspace compression (issue 3, item 10).
// Generates synthetic cells (M poses x D values: low-rank shading x texture, moving specular
// spikes, noise) or takes a folder exported earlier, exports them as .npy, times the C++
// compression, runs the NumPy reference (scripts/reference/eigen_reference.py) on the same files,
// checks both choose the same k per cell, measures the model file in every storage mode and
// prints everything as one JSON object.
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "host/eigen/cell_export.h"
#include "host/eigen/compress_cells.h"
#include "host/eigen/model_file.h"
#include "host/eigen/synthetic_cells.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU seconds of the calling thread: robust to other jobs sharing the cores, unlike wall time.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::vector<er::CellInput> MakeCells(int count, int poses, int texels, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<er::CellInput> cells;
  for (int i = 0; i < count; ++i) {
    er::CellInput c;
    c.cell_id = static_cast<std::uint32_t>(i);
    // Texel counts vary by +-10 %: cells differ in size, D = Y per texel + Cr, Cb per 4 texels.
    c.texels = texels * 9 / 10 + static_cast<int>(rng() % static_cast<std::uint64_t>(texels / 5 + 1));
    const int D = c.texels + 2 * ((c.texels + 3) / 4);
    er::SyntheticCellSpec s;
    s.poses = poses;
    s.values = D;
    s.rank = 2 + static_cast<int>(rng() % 4);
    s.highlights = static_cast<int>(rng() % 3);  // a third of the cells have no highlight
    s.highlight_gain = 40.0 + static_cast<double>(rng() % 80);
    s.seed = rng();
    c.X = er::MakeSyntheticCell(s);
    for (int m = 0; m < poses; ++m) c.poses.push_back(static_cast<std::uint32_t>(m));
    cells.push_back(std::move(c));
  }
  return cells;
}

// Best of `repeats` runs; with one thread the work runs on this thread, so cpu_seconds is its
// CPU time.
er::CompressResult TimedCompress(const std::vector<er::CellInput>& cells, er::CompressOptions o, int threads,
                                 int repeats, double* cpu_seconds = nullptr) {
  o.threads = threads;
  o.measure_error = false;  // the NumPy reference does not synthesise either
  er::CompressResult best;
  best.summary.seconds = 1e300;
  double best_cpu = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = ThreadCpuSeconds();
    er::CompressResult next = er::CompressCells(cells, o);
    best_cpu = std::min(best_cpu, ThreadCpuSeconds() - c0);
    if (next.summary.seconds < best.summary.seconds) best = std::move(next);
  }
  if (cpu_seconds) *cpu_seconds = best_cpu;
  return best;
}

// Mean |R - X| over every value, R synthesised from a model read back from its bytes.
double ModelError(const er::Model& model, const std::vector<er::CellInput>& cells) {
  double sum = 0, n = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    sum += (er::Synthesize(model.cells[i].basis) - cells[i].X).cwiseAbs().cast<double>().sum();
    n += static_cast<double>(cells[i].X.size());
  }
  return sum / n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Per-cell eigenspace compression: C++ vs NumPy speed, model sizes per storage mode"};
  int count = 300, poses = 120, texels = 400, threads = 2, repeats = 3, zstd_level = er::ModelWriteOptions{}.zstd_level;
  double eigenratio = 0.999;
  std::string mean = "per-texel", in_dir, dir, python = "/usr/bin/python3";
  std::string script = (std::filesystem::path(__FILE__).parent_path().parent_path() /
                        "scripts/reference/eigen_reference.py").string();
  bool keep = false, no_numpy = false;
  app.add_option("--cells", count, "synthetic cells");
  app.add_option("--poses", poses, "M, poses per cell");
  app.add_option("--texels", texels, "N, texels per cell (D = N + 2 ceil(N/4))");
  app.add_option("--in", in_dir, "use cells exported earlier (index.json) instead of synthetic ones");
  app.add_option("--dir", dir, "folder to export the cells to (default: a temporary folder)");
  app.add_option("--threads", threads, "C++ worker threads");
  app.add_option("--repeats", repeats, "C++ timing runs (best is kept)");
  app.add_option("--eigenratio", eigenratio, "T of Eq. 13");
  app.add_option("--mean", mean, "scalar | per-texel");
  app.add_option("--zstd-level", zstd_level, "zstd level of the storage-mode figures");
  app.add_option("--python", python, "Python with NumPy");
  app.add_option("--script", script, "the NumPy reference");
  app.add_flag("--keep", keep, "keep the exported folder");
  app.add_flag("--no-numpy", no_numpy, "skip the NumPy reference");
  CLI11_PARSE(app, argc, argv);

  try {
    std::vector<er::CellInput> cells;
    if (!in_dir.empty()) {
      cells = er::ImportCells(in_dir);
      dir = in_dir;
      keep = true;
    } else {
      cells = MakeCells(count, poses, texels, 2024);
      if (dir.empty())
        dir = (std::filesystem::temp_directory_path() / ("etex_bench_eigen_" + std::to_string(::getpid()))).string();
      er::ExportCells(dir, cells);
    }
    double values = 0, sum_d = 0, sum_n = 0, sum_m = 0;
    for (const auto& c : cells) {
      values += static_cast<double>(c.X.size());
      sum_d += static_cast<double>(c.X.cols());
      sum_n += c.texels;
      sum_m += static_cast<double>(c.X.rows());
    }
    const double n_cells = static_cast<double>(cells.size());

    er::CompressOptions o;
    o.eigen.eigenratio = eigenratio;
    o.eigen.mean = er::ParseMeanMode(mean);
    const er::CompressResult par = TimedCompress(cells, o, threads, repeats);
    double one_cpu = 0;
    const er::CompressResult one = TimedCompress(cells, o, 1, repeats, &one_cpu);

    nlohmann::json out;
    out["cells"] = cells.size();
    out["poses_avg"] = sum_m / n_cells;
    out["values_d_avg"] = sum_d / n_cells;
    out["texels_avg"] = sum_n / n_cells;
    out["eigenratio"] = eigenratio;
    out["mean"] = mean;
    out["cpp"] = {{"threads", par.summary.threads},
                  {"cells_per_s", n_cells / par.summary.seconds},
                  {"cells_per_s_1thread", n_cells / one.summary.seconds},
                  {"ms_per_cell_1thread", 1e3 * one.summary.seconds / n_cells},
                  {"cpu_ms_per_cell", 1e3 * one_cpu / n_cells}};

    // Both mean modes with error figures (issue 3 asks to measure both).
    er::CompressResult chosen;
    for (const char* mode : {"per-texel", "scalar"}) {
      er::CompressOptions m = o;
      m.eigen.mean = er::ParseMeanMode(mode);
      m.threads = threads;
      er::CompressResult r = er::CompressCells(cells, m);
      out["mean_modes"][mode] = {{"avg_k", r.summary.avg_k},
                                 {"compression_ratio", r.summary.compression_ratio},
                                 {"compression_ratio_d", r.summary.compression_ratio_d},
                                 {"error_per_value", r.summary.error_per_value},
                                 {"rms_error", r.summary.rms_error}};
      if (mode == mean) chosen = std::move(r);
    }
    out["avg_k"] = chosen.summary.avg_k;
    out["compression_ratio"] = chosen.summary.compression_ratio;
    out["compression_ratio_d"] = chosen.summary.compression_ratio_d;
    out["error_per_value"] = chosen.summary.error_per_value;

    // The model file in every storage mode.
    er::Model model;
    model.pose_count = static_cast<std::uint32_t>(poses);
    for (const auto& c : cells) model.pose_count = std::max<std::uint32_t>(model.pose_count, static_cast<std::uint32_t>(c.X.rows()));
    model.meta = {{"source", "bench_eigen synthetic cells"}};
    for (std::size_t i = 0; i < cells.size(); ++i)
      model.cells.push_back({cells[i].cell_id, cells[i].poses, chosen.cells[i].basis, {cells[i].texels}});
    double f32_bytes = 0;
    for (const char* quant : {"f32", "f32z", "q16", "q8"}) {
      er::ModelWriteOptions w;
      w.encoding = er::ParseModelEncoding(quant);
      w.zstd_level = zstd_level;
      auto t0 = Clock::now();
      const std::vector<std::uint8_t> bytes = er::EncodeModel(model, w);
      const double enc = Since(t0);
      t0 = Clock::now();
      const er::Model back = er::DecodeModel(bytes, quant);
      const double dec = Since(t0);
      if (std::string(quant) == "f32") f32_bytes = static_cast<double>(bytes.size());
      out["storage"][quant] = {{"bytes", bytes.size()},
                               {"vs_f32", static_cast<double>(bytes.size()) / f32_bytes},
                               {"essential_ratio", values / static_cast<double>(bytes.size())},
                               {"error_per_value", ModelError(back, cells)},
                               {"encode_s", enc},
                               {"decode_s", dec}};
    }
    for (const char* quant : {"q16", "q8"})
      for (int level : {1, 3, 9, 15, 19, 22}) {
        er::ModelWriteOptions w;
        w.encoding = er::ParseModelEncoding(quant);
        w.zstd_level = level;
        const auto t0 = Clock::now();
        const std::size_t n = er::EncodeModel(model, w).size();
        out["zstd_levels"][quant][std::to_string(level)] = {{"bytes", n}, {"encode_s", Since(t0)}};
      }

    if (!no_numpy) {
      // The child gets Debian's NumPy without the OpenBLAS overrides of this environment.
      const std::string ref_json = dir + "/numpy_reference.json";
      const std::string cmd = "env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE '" + python + "' '" + script + "' '" +
                              dir + "' --eigenratio " + std::to_string(eigenratio) + " --mean " + mean +
                              " --zero-eigen-rel " + std::to_string(o.eigen.zero_eigen_rel) + " --out '" + ref_json + "'";
      if (std::system(cmd.c_str()) != 0) throw er::Error("NumPy reference failed: " + cmd);
      std::ifstream f(ref_json);
      const nlohmann::json ref = nlohmann::json::parse(f);
      int mismatches = 0;
      nlohmann::json examples = nlohmann::json::array();
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const int k_ref = ref["cells"][i]["k"].get<int>(), k = par.cells[i].basis.k();
        if (ref["cells"][i]["id"].get<std::uint32_t>() != cells[i].cell_id || k_ref != k) {
          ++mismatches;
          if (examples.size() < 5) examples.push_back({{"id", cells[i].cell_id}, {"k_cpp", k}, {"k_numpy", k_ref}});
        }
      }
      const double np_rate = ref["cells_per_s"].get<double>();
      const double np_cpu_ms = 1e3 * ref["cpu_seconds"].get<double>() / n_cells;
      out["numpy"] = {{"cells_per_s", np_rate}, {"cpu_ms_per_cell", np_cpu_ms}, {"version", ref["numpy"]}};
      out["speed_ratio_cpu"] = np_cpu_ms / (1e3 * one_cpu / n_cells);
      out["k_match"] = mismatches == 0;
      out["k_mismatches"] = mismatches;
      if (mismatches) out["k_mismatch_examples"] = examples;
      out["speed_ratio"] = (n_cells / par.summary.seconds) / np_rate;
      out["speed_ratio_1thread"] = (n_cells / one.summary.seconds) / np_rate;
    }
    if (!keep) std::filesystem::remove_all(dir);
    std::cout << out.dump(1) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "bench_eigen: " << e.what() << "\n";
    return 1;
  }
}
