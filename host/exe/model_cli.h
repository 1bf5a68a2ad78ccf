#pragma once
// The options etex compress and etex eval-interp share: how frames are cut into cells and how the
// cells' eigenspaces are kept and stored, so a held-out run compresses exactly as compress does.
#include <string>

#include <CLI/CLI.hpp>

#include "host/synth/compress_job.h"

namespace er {

struct ModelCli {
  std::string mean = "texel", quant = "q8", cell_size = "fixed", chroma = "411";
  CLI::Option* texel_opt = nullptr;
  CLI::Option* visible_opt = nullptr;

  // Binds the options to `o`'s fields; call Apply(o) after parsing.
  void Add(CLI::App& app, CompressJobOptions& o) {
    app.add_option("--eigenratio", o.compress.eigen.eigenratio, "eigen ratio threshold T (Eq. 13)")
        ->capture_default_str();
    app.add_option("--mean", mean, "mean removed per cell: texel (per-texel) | scalar (the paper's E)")
        ->capture_default_str();
    app.add_option("--quant", quant, "storage of V and G: f32 | f32z | q16 | q8")->capture_default_str();
    // On the default simulated capture (GT mesh and poses, q8, format v3): 0.3 gives 8.0 MB at 1.437
    // error per pixel, 0.6 gives 6.0 MB at 1.549 and 1.0 gives 5.3 MB at 1.780 (float32: 1.391). 0.6
    // leaves a margin below issue 3's 1.6 (0.7: 1.597; docs/cells.md, "Model size").
    o.write.quant_error = 0.6;
    app.add_option("--quant-error", o.write.quant_error,
                   "q8/q16: RMS error per value (0..255) quantising V and G may add; coarser steps for "
                   "low-variance dimensions (0: steps from the code width alone)")
        ->capture_default_str();
    app.add_option("--zstd-level", o.write.zstd_level,
                   "zstd level of the model body, 1..22 (19: about 7 % smaller than 9, but a 20-30 s write "
                   "on the default capture against 2 s)")
        ->check(CLI::Range(1, 22))
        ->capture_default_str();
    app.add_option("--cell-size", cell_size,
                   "fixed (the paper: from the largest triangle) | adaptive (per triangle) | chart (one cell per "
                   "chart of neighbouring triangles, one texel grid across them; --texel-px 0.8 by default there)")
        ->capture_default_str();
    app.add_option("--chart-normal-dot", o.cells.chart.normal_dot,
                   "chart mode: a triangle joins a chart when its normal . the seed's is at least this")
        ->capture_default_str();
    app.add_option("--chart-max-faces", o.cells.chart.max_faces, "chart mode: triangles per chart at most")
        ->capture_default_str();
    app.add_option("--chart-gutter", o.cells.chart.gutter,
                   "chart mode: stored texels this many grid steps around a chart's triangles (with a rim, 0 "
                   "stores the strip between two charts once)")
        ->capture_default_str();
    app.add_option("--chart-rim", o.cells.chart.rim,
                   "chart mode: grid steps beyond the stored texels whose values synthesis borrows from the "
                   "neighbouring chart (0: none; costs no bytes)")
        ->capture_default_str();
    texel_opt = app.add_option("--texel-px", o.cells.texel_px,
                               "pixels per texel step at a triangle's largest projection (chart cells: 0.8)")
                    ->capture_default_str();
    app.add_option("--max-side", o.cells.max_side, "largest cell side S")->capture_default_str();
    app.add_option("--chroma", chroma, "chroma layout: 411 (the paper) | 444")->capture_default_str();
    visible_opt = app.add_option("--min-visible", o.cells.min_visible,
                                 "fraction of a cell's texels that must be visible for a pose to give it a row "
                                 "(chart cells: 0.1; a chart is often half seen, and a pose without a row is "
                                 "drawn from its neighbour's)")
                      ->capture_default_str();
    app.add_option("--unmix", o.cells.unmix_subsamples,
                   "un-mix silhouette pixels from the black backdrop before sampling them: n x n sub-pixel "
                   "rays per silhouette pixel (0: sample pixels as they are; use 0 for a lit backdrop)")
        ->capture_default_str();
    app.add_option("--impute-iters", o.cells.impute_iters, "low-rank imputation rounds for occluded texels")
        ->capture_default_str();
    app.add_option("--memory-mb", o.cells.memory_mb, "memory for cell rows held at once")->capture_default_str();
  }

  // The parsed names into `o`, and the chart mode's own defaults where the user gave none;
  // throws er::Error naming a bad value.
  void Apply(CompressJobOptions& o) const {
    o.compress.eigen.mean = ParseMeanMode(mean == "texel" ? "per-texel" : mean);
    o.write.encoding = ParseModelEncoding(quant);
    o.cells.cell_size = ParseCellSizeMode(cell_size);
    if (o.cells.cell_size == CellSizeMode::kChart) {
      if (texel_opt->count() == 0) o.cells.texel_px = ChartOptions{}.texel_px;
      if (visible_opt->count() == 0) o.cells.min_visible = 0.1;
    }
    o.cells.chroma = ParseChromaLayout(chroma.c_str());
  }
};

}  // namespace er
