#include "host/report/spectrum_rebuild.h"

#include "common/log.h"
#include "host/cells/cell_builder.h"
#include "host/synth/spectrum.h"

namespace er {

nlohmann::json RebuildSpectrum(const SynthModel& m, const std::vector<CellFrame>& frames, int max_dims,
                               int threads) {
  const nlohmann::json& o = m.meta.options;
  CellOptions cells;
  cells.cell_size = m.meta.cell_size;
  cells.chroma = m.meta.chroma;
  cells.texel_px = m.meta.texel_px;
  if (m.meta.max_side > 0) cells.max_side = m.meta.max_side;
  cells.min_visible = o.value("min_visible", cells.min_visible);
  cells.impute_iters = o.value("impute_iters", cells.impute_iters);
  cells.unmix_subsamples = o.value("unmix_subsamples", 0);  // models from before it sampled pixels as they are
  cells.threads = threads;
  cells.progress_every = 0;
  CompressOptions compress;
  compress.eigen.eigenratio = o.value("eigenratio", compress.eigen.eigenratio);
  if (o.contains("mean")) compress.eigen.mean = ParseMeanMode(o["mean"].get<std::string>());
  compress.eigen.all_eigenvalues = true;
  compress.keep_eigenvalues = true;
  compress.measure_error = false;
  compress.threads = threads;
  ThrowIfError(cells.Check());
  ThrowIfError(compress.Check());

  SpectrumAccumulator acc(max_dims);
  CellBuildStats stats;
  Log("report")->info("rebuilding the cells of {} frames for the spectrum", frames.size());
  const FrameLoader load = [&](std::size_t i) { return LoadFrameImage(frames[i]); };
  const CellSink sink = [&](std::vector<CellInput>& batch) {
    acc.Add(CompressCells(batch, compress));
    batch.clear();
  };
  if (m.atlas) {
    BuildChartCells(m.mesh, *m.caster, frames, load, *m.atlas, cells, compress.eigen, sink, stats);
  } else {
    const TriangleSizes sizes = MeasureTriangles(m.mesh, frames);
    BuildCells(m.mesh, *m.caster, frames, load, CellSides(sizes, cells, nullptr), cells, compress.eigen, sink, stats);
  }
  nlohmann::json j = acc.Summary();
  j["source"] = "rebuilt by etex report from the capture with the model's options";
  return j;
}

}  // namespace er
