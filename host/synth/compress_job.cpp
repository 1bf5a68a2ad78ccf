#include "host/synth/compress_job.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "common/log.h"
#include "host/eigen/cell_export.h"
#include "host/synth/image_error.h"
#include "host/synth/render_view.h"
#include "host/synth/spectrum.h"

namespace er {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The figures of one light's cells (or, summed, of the whole model).
struct LightTotals {
  int light_id = -1;
  std::size_t poses = 0, cells = 0, first_cell = 0, k_max = 0;
  double k_sum = 0, raw3n = 0, stored3n = 0, abs_cells = 0, values = 0, raw_values = 0;
  double model_bytes = 0, seconds = 0, error_per_pixel = 0, psnr_db = 0;

  void Add(const LightTotals& o) {
    poses += o.poses, cells += o.cells, k_max = std::max(k_max, o.k_max);
    k_sum += o.k_sum, raw3n += o.raw3n, stored3n += o.stored3n, abs_cells += o.abs_cells;
    values += o.values, raw_values += o.raw_values;
  }
  // The keys shared by the top level and each light.
  void PutRatios(nlohmann::json& j, double bytes) const {
    j["avg_dims"] = cells ? k_sum / static_cast<double>(cells) : 0.0;
    j["max_dims"] = k_max;
    j["compression_ratio"] = stored3n > 0 ? raw3n / stored3n : 0.0;
    // The raw of Eq. 14's numerator at one byte a value: the cell images as 24-bit RGB, 3N values
    // a pose. The paper puts the gap between the two ratios down to data types alone, and the raw
    // must not depend on how it is compressed (4:1:1 is part of the compression, as in the paper).
    j["essential_ratio"] = bytes > 0 ? raw3n / bytes : 0.0;
    // The same bytes against the rows as the eigenspaces see them (YCrCb 4:1:1, D values a pose):
    // what essential_ratio meant up to session 6.
    j["essential_ratio_subsampled"] = bytes > 0 ? raw_values / bytes : 0.0;
    j["raw_cell_bytes"] = raw3n;              // sum 3MN: RGB cell images, one byte a value
    j["subsampled_cell_bytes"] = raw_values;  // sum M*D: the YCrCb rows as decomposed
    j["cell_error_per_value"] = values > 0 ? abs_cells / values : 0.0;
  }
  nlohmann::json ToJson(bool evaluated) const {
    nlohmann::json j{{"light_id", light_id}, {"cells", cells}, {"poses", poses}};
    PutRatios(j, model_bytes);
    j["model_bytes"] = model_bytes;  // this light's cells encoded alone
    j["seconds"] = seconds;          // cells and eigenspaces of this light (not the evaluation)
    j["error_per_pixel"] = evaluated ? nlohmann::json(error_per_pixel) : nlohmann::json(nullptr);
    j["psnr_db"] = evaluated ? nlohmann::json(psnr_db) : nlohmann::json(nullptr);
    return j;
  }
};

// Pools one light's build statistics into the model's.
void AddBuildStats(CellBuildStats& all, const CellBuildStats& s, bool first) {
  all.triangles = s.triangles;  // every light sees the same mesh
  all.cells += s.cells, all.rows += s.rows, all.rows_partial += s.rows_partial;
  all.rows_dropped += s.rows_dropped, all.values += s.values, all.texels_imputed += s.texels_imputed;
  all.max_edge_px = std::max(all.max_edge_px, s.max_edge_px);
  all.fixed_side = std::max(all.fixed_side, s.fixed_side);
  const double n = static_cast<double>(all.cells), ns = static_cast<double>(s.cells);
  all.avg_side = first ? s.avg_side : (n > 0 ? (all.avg_side * (n - ns) + s.avg_side * ns) / n : 0.0);
  all.passes += s.passes;
  all.seconds_warp += s.seconds_warp, all.seconds_impute += s.seconds_impute;
}

}  // namespace

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

Status CompressJobOptions::Check() const {
  ER_RETURN_IF_ERROR(cells.Check());
  ER_RETURN_IF_ERROR(compress.Check());
  ER_RETURN_IF_ERROR(write.Check());
  if (out.empty()) return {Code::kInvalidArgument, "no output model path"};
  if (spectrum_dims < 0) return {Code::kInvalidArgument, "spectrum_dims must be >= 0 (0 = none)"};
  if (background_level < 0 || background_level > 254)
    return {Code::kInvalidArgument, "background_level must be in [0, 254]"};
  return Status::Ok();
}

nlohmann::json RunCompressJob(const TriMesh& mesh, const std::string& mesh_path,
                              const std::vector<CellFrame>& frames, const FrameLoader& load,
                              const CompressJobOptions& options) {
  ThrowIfError(options.Check());
  auto log = Log("compress");
  const auto t_all = Clock::now();
  std::unique_ptr<RayCaster> caster;
  ThrowIfError(RayCaster::Create(mesh, caster));

  const TriangleSizes sizes = MeasureTriangles(mesh, frames);
  double max_edge = 0;
  const std::vector<int> sides = CellSides(sizes, options.cells, &max_edge);
  const bool charts = options.cells.cell_size == CellSizeMode::kChart;
  ChartAtlas atlas;
  if (charts) {
    // From the pose table as the model will store it, so synthesis grows the same charts.
    CellModelMeta table;
    table.poses = frames;
    table.lights = {-1};
    atlas = BuildChartAtlas(mesh, CellModelMeta::FromJson(table.ToJson()).poses, options.cells.ChartFor());
    std::size_t texels = 0;
    for (const Chart& c : atlas.charts) texels += c.texels.size();
    log->info("{} charts over {} triangles, {} texels", atlas.charts.size(), mesh.faces.size(), texels);
  }

  // One light at a time: each light's frames give their own cells and eigenspaces (the
  // paper's per-light sequences), all in one model whose pose table holds every frame.
  std::vector<int> lights;
  for (const CellFrame& f : frames)
    if (std::find(lights.begin(), lights.end(), f.light_id) == lights.end()) lights.push_back(f.light_id);
  std::sort(lights.begin(), lights.end());

  Model model;
  model.pose_count = static_cast<std::uint32_t>(frames.size());
  std::vector<LightTotals> per_light(lights.size());
  CellBuildStats stats;
  double seconds_pca = 0;
  // The cells' eigenspaces; with the spectrum, each cell also lists its first spectrum_dims
  // eigenvalues (a little more bisection, the vectors unchanged) for the accumulator.
  CompressOptions pca = options.compress;
  if (options.spectrum_dims > 0) pca.keep_eigenvalues = true, pca.eigen.list_eigenvalues = options.spectrum_dims;
  std::vector<SpectrumAccumulator> spectra(lights.size(), SpectrumAccumulator(std::max(1, options.spectrum_dims)));
  std::vector<CellInput> exported;  // options.export_cells: the first light's cell matrices
  const auto t_cells = Clock::now();
  for (std::size_t li = 0; li < lights.size(); ++li) {
    LightTotals& L = per_light[li];
    L.light_id = lights[li];
    const auto t_light = Clock::now();
    std::vector<std::size_t> global;  // light frame index -> model pose index
    std::vector<CellFrame> light_frames;
    for (std::size_t p = 0; p < frames.size(); ++p)
      if (frames[p].light_id == L.light_id) global.push_back(p), light_frames.push_back(frames[p]);
    L.poses = light_frames.size();
    L.first_cell = model.cells.size();
    if (lights.size() > 1) log->info("light {}: {} frames", L.light_id, light_frames.size());
    CellBuildStats ls;
    const CellSink sink = [&](std::vector<CellInput>& batch) {
                 if (!options.export_cells.empty() && li == 0) exported.insert(exported.end(), batch.begin(), batch.end());
                 const auto t0 = Clock::now();
                 CompressResult r = CompressCells(batch, pca);
                 if (options.spectrum_dims > 0) spectra[li].Add(r);
                 seconds_pca += Since(t0);
                 for (std::size_t i = 0; i < batch.size(); ++i) {
                   const double M = static_cast<double>(batch[i].X.rows()), n3 = 3.0 * batch[i].texels;
                   const double k = r.cells[i].basis.k();
                   L.k_sum += k;
                   L.k_max = std::max<std::size_t>(L.k_max, r.cells[i].basis.k());
                   L.raw3n += M * n3;
                   L.stored3n += k * (M + n3);
                   L.abs_cells += r.cells[i].abs_error_sum;
                   L.values += M * static_cast<double>(batch[i].X.cols());
                   ModelCell mc;
                   mc.cell_id = batch[i].cell_id;
                   mc.poses.reserve(batch[i].poses.size());
                   for (std::uint32_t q : batch[i].poses) mc.poses.push_back(static_cast<std::uint32_t>(global.at(q)));
                   mc.basis = std::move(r.cells[i].basis);
                   // Triangle cells: S; chart cells: N, which synthesis checks against the chart it grows.
                   mc.extra = {charts ? batch[i].texels : sides[batch[i].cell_id]};
                   model.cells.push_back(std::move(mc));
                 }
                 batch.clear();
               };
    const FrameLoader light_load = [&](std::size_t i) { return load(global[i]); };
    if (charts)
      BuildChartCells(mesh, *caster, light_frames, light_load, atlas, options.cells, options.compress.eigen, sink, ls);
    else
      BuildCells(mesh, *caster, light_frames, light_load, sides, options.cells, options.compress.eigen, sink, ls);
    L.cells = model.cells.size() - L.first_cell;
    L.raw_values = ls.values;
    L.seconds = Since(t_light);
    AddBuildStats(stats, ls, li == 0);
  }
  const double seconds_cells = Since(t_cells) - seconds_pca;
  if (!options.export_cells.empty()) {
    ExportCells(options.export_cells, exported);
    log->info("{} cells of light {} exported to {}", exported.size(), lights.front(), options.export_cells);
    exported = {};
  }

  CellModelMeta meta;
  meta.mesh_path = std::filesystem::absolute(mesh_path).string();
  FileChecksum(mesh_path, meta.mesh_crc32c, meta.mesh_bytes);
  meta.faces = mesh.faces.size();
  meta.chroma = options.cells.chroma;
  meta.cell_size = options.cells.cell_size;
  meta.texel_px = options.cells.texel_px;
  meta.max_side = options.cells.max_side;
  meta.fixed_side = stats.fixed_side;
  meta.chart = options.cells.ChartFor();
  meta.lights = lights.empty() ? std::vector<int>{-1} : lights;
  meta.poses = frames;
  for (CellFrame& f : meta.poses) f.image_path.clear();
  meta.options = {{"eigenratio", options.compress.eigen.eigenratio},
                  {"mean", MeanModeName(options.compress.eigen.mean)},
                  {"quant", ModelEncodingName(options.write.encoding)},
                  {"quant_error", options.write.quant_error},
                  {"min_visible", options.cells.min_visible},
                  {"impute_iters", options.cells.impute_iters},
                  {"unmix_subsamples", options.cells.unmix_subsamples}};
  model.meta = meta.ToJson();
  // Each light's share of the file: its cells encoded alone (same meta, so the meta's bytes are
  // in every share; only worth the time when there are several lights).
  if (lights.size() > 1) {
    for (LightTotals& L : per_light) {
      Model part;
      part.meta = model.meta;
      part.pose_count = model.pose_count;
      part.cells.assign(model.cells.begin() + static_cast<std::ptrdiff_t>(L.first_cell),
                        model.cells.begin() + static_cast<std::ptrdiff_t>(L.first_cell + L.cells));
      L.model_bytes = static_cast<double>(EncodeModel(part, options.write).size());
    }
  }
  const auto t_write = Clock::now();
  if (const auto parent = std::filesystem::path(options.out).parent_path(); !parent.empty())
    std::filesystem::create_directories(parent);
  WriteModel(options.out, model, options.write);
  const double seconds_write = Since(t_write);
  const double model_bytes = static_cast<double>(std::filesystem::file_size(options.out));
  if (lights.size() == 1) per_light[0].model_bytes = model_bytes;
  const std::size_t cell_count = model.cells.size();
  model = Model{};  // the evaluation reads the file back: the metrics are those of what is stored

  LightTotals all;
  for (const LightTotals& L : per_light) all.Add(L);
  nlohmann::json j;
  j["cells"] = cell_count;
  j["poses"] = frames.size();
  all.PutRatios(j, model_bytes);
  j["model_bytes"] = model_bytes;
  j["triangles"] = stats.triangles;
  j["rows"] = stats.rows;
  j["rows_partial"] = stats.rows_partial;
  j["rows_dropped"] = stats.rows_dropped;
  j["values_imputed"] = stats.texels_imputed;
  j["max_edge_px"] = max_edge;
  j["cell_side_max"] = stats.fixed_side;
  j["cell_side_avg"] = stats.avg_side;
  j["frame_passes"] = stats.passes;
  j["eigenratio"] = options.compress.eigen.eigenratio;
  j["mean"] = MeanModeName(options.compress.eigen.mean);
  j["quant"] = ModelEncodingName(options.write.encoding);
  j["quant_error"] = options.write.quant_error;
  j["cell_size"] = CellSizeModeName(options.cells.cell_size);
  j["chroma"] = ChromaLayoutName(options.cells.chroma);
  j["min_visible"] = options.cells.min_visible;
  j["unmix_subsamples"] = options.cells.unmix_subsamples;
  j["model"] = options.out;

  double seconds_eval = 0;
  if (options.evaluate) {
    const auto t_eval = Clock::now();
    std::unique_ptr<SynthModel> sm = SynthModel::Open(ReadModel(options.out), mesh);
    ErrorStats total;
    std::vector<ErrorStats> light_err(lights.size());
    if (!options.synth_dir.empty()) std::filesystem::create_directories(options.synth_dir);
    for (std::size_t p = 0; p < frames.size(); ++p) {
      const SynthImage s = RenderView(*sm, frames[p].cam_from_world, frames[p].intrinsics,
                                      CapturedPoseCoefficients(p),
                                      RenderOptions{2, options.compress.threads, frames[p].light_id});
      const ErrorStats e = CompareImages(load(p), s, options.background_level);
      total.Add(e);
      light_err[static_cast<std::size_t>(std::find(lights.begin(), lights.end(), frames[p].light_id) -
                                         lights.begin())].Add(e);
      if (!options.synth_dir.empty()) {
        char name[32];
        std::snprintf(name, sizeof name, "/%06zu.png", p);
        ThrowIfError(WritePng(options.synth_dir + name, s.rgb));
      }
      if (options.cells.progress_every > 0 && (p + 1) % options.cells.progress_every == 0)
        log->info("evaluate: frame {}/{}: error per pixel so far {:.3f}", p + 1, frames.size(),
                  total.ErrorPerPixel());
    }
    seconds_eval = Since(t_eval);
    j["error_per_pixel"] = total.ErrorPerPixel();
    j["psnr_db"] = total.PsnrDb();
    j["object_pixels"] = total.pixels;
    j["error_breakdown"] = {
        {"uncovered_pixels", total.uncovered}, {"uncovered_error", ErrorStats::Per(total.uncovered_abs, total.uncovered)},
        {"silhouette_pixels", total.silhouette}, {"silhouette_error", ErrorStats::Per(total.silhouette_abs, total.silhouette)},
        {"interior_error", ErrorStats::Per(total.abs_sum - total.silhouette_abs, total.pixels - total.silhouette)},
        {"stand_in_pixels", total.approx}, {"stand_in_error", ErrorStats::Per(total.approx_abs, total.approx)},
        {"error_share_silhouette", total.abs_sum > 0 ? total.silhouette_abs / total.abs_sum : 0.0},
        {"error_share_stand_in", total.abs_sum > 0 ? total.approx_abs / total.abs_sum : 0.0}};
    for (std::size_t li = 0; li < lights.size(); ++li) {
      per_light[li].error_per_pixel = light_err[li].ErrorPerPixel();
      per_light[li].psnr_db = light_err[li].PsnrDb();
    }
  } else {
    j["error_per_pixel"] = nullptr;
    j["psnr_db"] = nullptr;
  }
  j["seconds"] = Since(t_all);
  j["stage_seconds"] = {{"cells", seconds_cells}, {"warp", stats.seconds_warp}, {"impute", stats.seconds_impute},
                        {"pca", seconds_pca}, {"write", seconds_write}, {"evaluate", seconds_eval}};
  j["peak_rss_mb"] = PeakRssMb();
  j["lights"] = nlohmann::json::array();
  for (std::size_t li = 0; li < per_light.size(); ++li) {
    j["lights"].push_back(per_light[li].ToJson(options.evaluate));
    if (options.spectrum_dims > 0) j["lights"].back()["spectrum"] = spectra[li].Summary();
  }
  // etex report draws the model's first light (lights are sorted).
  if (options.spectrum_dims > 0 && !spectra.empty()) j["spectrum"] = j["lights"][0]["spectrum"];
  return j;
}

}  // namespace er
