#include "host/synth/compress_job.h"

#include <sys/resource.h>

#include <chrono>
#include <filesystem>

#include "common/log.h"
#include "host/synth/image_error.h"
#include "host/synth/render_view.h"

namespace er {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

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

  Model model;
  model.pose_count = static_cast<std::uint32_t>(frames.size());
  double k_sum = 0, raw3n = 0, stored3n = 0, abs_cells = 0, values = 0, seconds_pca = 0;
  std::size_t k_max = 0;
  CellBuildStats stats;
  const auto t_cells = Clock::now();
  BuildCells(mesh, *caster, frames, load, sides, options.cells, options.compress.eigen,
             [&](std::vector<CellInput>& batch) {
               const auto t0 = Clock::now();
               CompressResult r = CompressCells(batch, options.compress);
               seconds_pca += Since(t0);
               for (std::size_t i = 0; i < batch.size(); ++i) {
                 const double M = static_cast<double>(batch[i].X.rows()), n3 = 3.0 * batch[i].texels;
                 const double k = r.cells[i].basis.k();
                 k_sum += k;
                 k_max = std::max<std::size_t>(k_max, r.cells[i].basis.k());
                 raw3n += M * n3;
                 stored3n += k * (M + n3);
                 abs_cells += r.cells[i].abs_error_sum;
                 values += M * static_cast<double>(batch[i].X.cols());
                 ModelCell mc;
                 mc.cell_id = batch[i].cell_id;
                 mc.poses = std::move(batch[i].poses);
                 mc.basis = std::move(r.cells[i].basis);
                 mc.extra = {sides[batch[i].cell_id]};
                 model.cells.push_back(std::move(mc));
               }
               batch.clear();
             },
             stats);
  const double seconds_cells = Since(t_cells) - seconds_pca;

  CellModelMeta meta;
  meta.mesh_path = std::filesystem::absolute(mesh_path).string();
  FileChecksum(mesh_path, meta.mesh_crc32c, meta.mesh_bytes);
  meta.faces = mesh.faces.size();
  meta.chroma = options.cells.chroma;
  meta.cell_size = options.cells.cell_size;
  meta.texel_px = options.cells.texel_px;
  meta.max_side = options.cells.max_side;
  meta.fixed_side = stats.fixed_side;
  meta.light_id = frames.empty() ? -1 : frames[0].light_id;
  meta.poses = frames;
  for (CellFrame& f : meta.poses) f.image_path.clear();
  meta.options = {{"eigenratio", options.compress.eigen.eigenratio},
                  {"mean", MeanModeName(options.compress.eigen.mean)},
                  {"quant", ModelEncodingName(options.write.encoding)},
                  {"min_visible", options.cells.min_visible},
                  {"impute_iters", options.cells.impute_iters}};
  model.meta = meta.ToJson();
  const auto t_write = Clock::now();
  if (const auto parent = std::filesystem::path(options.out).parent_path(); !parent.empty())
    std::filesystem::create_directories(parent);
  WriteModel(options.out, model, options.write);
  const double seconds_write = Since(t_write);
  const double model_bytes = static_cast<double>(std::filesystem::file_size(options.out));
  const std::size_t cell_count = model.cells.size();
  model = Model{};  // the evaluation reads the file back: the metrics are those of what is stored

  nlohmann::json j;
  j["cells"] = cell_count;
  j["poses"] = frames.size();
  j["avg_dims"] = cell_count ? k_sum / static_cast<double>(cell_count) : 0.0;
  j["max_dims"] = k_max;
  j["compression_ratio"] = stored3n > 0 ? raw3n / stored3n : 0.0;
  j["essential_ratio"] = model_bytes > 0 ? static_cast<double>(stats.values) / model_bytes : 0.0;
  j["model_bytes"] = model_bytes;
  j["raw_cell_bytes"] = stats.values;
  j["cell_error_per_value"] = values > 0 ? abs_cells / values : 0.0;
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
  j["cell_size"] = CellSizeModeName(options.cells.cell_size);
  j["chroma"] = ChromaLayoutName(options.cells.chroma);
  j["min_visible"] = options.cells.min_visible;
  j["model"] = options.out;

  double seconds_eval = 0;
  if (options.evaluate) {
    const auto t_eval = Clock::now();
    std::unique_ptr<SynthModel> sm = SynthModel::Open(ReadModel(options.out), mesh);
    ErrorStats total;
    if (!options.synth_dir.empty()) std::filesystem::create_directories(options.synth_dir);
    for (std::size_t p = 0; p < frames.size(); ++p) {
      const SynthImage s = RenderView(*sm, frames[p].cam_from_world, frames[p].intrinsics,
                                      CapturedPoseCoefficients(p), RenderOptions{2, options.compress.threads});
      total.Add(CompareImages(load(p), s, options.background_level));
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
  } else {
    j["error_per_pixel"] = nullptr;
    j["psnr_db"] = nullptr;
  }
  j["seconds"] = Since(t_all);
  j["stage_seconds"] = {{"cells", seconds_cells}, {"warp", stats.seconds_warp}, {"impute", stats.seconds_impute},
                        {"pca", seconds_pca}, {"write", seconds_write}, {"evaluate", seconds_eval}};
  j["peak_rss_mb"] = PeakRssMb();
  return j;
}

}  // namespace er
