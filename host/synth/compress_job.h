#pragma once
// The whole `etex compress` stage as a function: cells from the frames, per-cell eigenspaces,
// the model file, then every captured pose synthesised from the file as written and compared
// with its real image. Returns the metrics as one JSON object (keys in docs/cells.md).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/mesh.h"
#include "host/cells/cell_builder.h"
#include "host/cells/cell_model_meta.h"
#include "host/eigen/compress_cells.h"
#include "host/eigen/model_file.h"

namespace er {

struct CompressJobOptions {
  // Cells: size mode, chroma layout, partly visible rows, memory budget.
  CellOptions cells;
  // Per-cell eigenspaces: threshold T, mean mode, threads.
  CompressOptions compress;
  // Model file storage (--quant).
  ModelWriteOptions write;
  // Where the model goes.
  std::string out;
  // Synthesise every captured pose and measure the error (the metrics' error_per_pixel, psnr_db).
  bool evaluate = true;
  // Real pixels brighter than this (largest channel) count as object even where the mesh is not.
  int background_level = 12;
  // Also write the synthesised frames as PNG into this folder ("" = none).
  std::string synth_dir;
  // Also write every cell matrix of the first light here (cell_NNNNNN.npy + index.json, the input
  // of bench_eigen --in), so the speed benchmark runs on a capture's own cells ("" = none).
  std::string export_cells;
  // Figure 4's spectrum (host/synth/spectrum.h) over this many dimensions, stored in the
  // metrics as "spectrum" (and per light) so etex report need not cut the cells again; 0 = none.
  int spectrum_dims = 30;

  Status Check() const;
};

// `mesh_path` is recorded in the model (with its CRC); `frames` become the model's pose table.
nlohmann::json RunCompressJob(const TriMesh& mesh, const std::string& mesh_path,
                              const std::vector<CellFrame>& frames, const FrameLoader& load,
                              const CompressJobOptions& options);

// Peak resident set of this process so far (MB), from getrusage.
double PeakRssMb();

}  // namespace er
