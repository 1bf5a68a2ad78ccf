#pragma once
// Options of the cell stage (host/cells): how triangles become cells and which rows are kept.
#include <string>

#include "common/status.h"
#include "host/cells/cell_layout.h"
#include "host/cells/chart_atlas.h"

namespace er {

enum class CellSizeMode : std::uint8_t {
  kFixed = 0,     // one S for every cell, from the largest projected triangle edge (the paper)
  kAdaptive = 1,  // S per triangle from its own largest projected edge (the paper's future work)
  kChart = 2,     // one cell per chart of neighbouring triangles, one texel grid across them (chart_atlas.h)
};
const char* CellSizeModeName(CellSizeMode m);  // "fixed" | "adaptive"
CellSizeMode ParseCellSizeMode(const std::string& s);  // throws er::Error

struct CellOptions {
  // Fixed (paper) or per-triangle cell resolution.
  CellSizeMode cell_size = CellSizeMode::kFixed;
  // Pixels per texel step along the largest projected edge: S = ceil(edge_px / texel_px).
  double texel_px = 1.0;
  // Upper bound on S (a sliver seen up close must not blow up every fixed-size cell).
  int max_side = 32;
  // Chroma layout of a row (411 = the paper).
  ChromaLayout chroma = ChromaLayout::k411;
  // A pose gives the cell a row only when at least this fraction of its texels is visible; the
  // occluded texels of a kept row are imputed (low rank), poses below it give no row and
  // synthesis falls back to the nearest pose's row (docs/cells.md).
  double min_visible = 0.3;
  // Un-mix the object's silhouette pixels from the black background before sampling them
  // (coverage_mask.h; n x n sub-pixel rays per silhouette pixel, 0 = sample pixels as they are).
  // Right for a black backdrop (the simulated rig's and the paper's); a lit backdrop needs 0.
  int unmix_subsamples = 2;
  // Low-rank imputation of occluded texels: rounds when most rows are partial (0: per-texel mean).
  int impute_iters = 5;
  // Worker threads; 0 = hardware concurrency.
  int threads = 0;
  // Memory for the cell rows held at once (MB); larger captures take several passes over the
  // frames, each for a range of triangles (frames are re-read, the visibility is not redone).
  double memory_mb = 768;
  // A progress log line every this many frames (0: none).
  int progress_every = 10;
  // Chart mode: how charts grow (its texel_px and chroma are the two above; ChartFor fills them).
  ChartOptions chart;
  ChartOptions ChartFor() const {
    ChartOptions c = chart;
    c.texel_px = texel_px;
    c.chroma = chroma;
    return c;
  }

  Status Check() const;
};

}  // namespace er
