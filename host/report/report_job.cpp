#include "host/report/report_job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>

#include "common/atomic_file.h"
#include "common/json_reader.h"
#include "common/log.h"
#include "host/cells/parallel.h"
#include "host/report/cell_stats.h"
#include "host/report/error_map.h"
#include "host/report/html_page.h"
#include "host/report/paper_table.h"
#include "host/report/spectrum_rebuild.h"
#include "host/report/svg_plot.h"
#include "host/synth/image_error.h"
#include "host/synth/interp.h"
#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"

namespace er {
namespace {

namespace fs = std::filesystem;

std::string Fmt(double v, int prec = 2) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}
std::string FmtJ(const nlohmann::json& j, const char* key, int prec = 2, const char* suffix = "") {
  if (!j.contains(key) || !j[key].is_number()) return "-";
  return Fmt(j[key].get<double>(), prec) + suffix;
}

void WriteText(const std::string& dir, const std::string& name, const std::string& text) {
  ThrowIfError(WriteFileAtomic((fs::path(dir) / name).string(), text));
}

// Table 1: this capture's row beside the paper's.
void AddTable(HtmlPage& page, const nlohmann::json& metrics, nlohmann::json& summary) {
  page.Heading("Table 1: dimensions, compression and error");
  const std::string name = "this capture (T = " + FmtJ(metrics, "eigenratio", 4) + ", " +
                           metrics.value("quant", std::string("?")) + ", mean " +
                           metrics.value("mean", std::string("?")) + ")";
  std::vector<std::vector<std::string>> rows;
  rows.push_back({name, FmtJ(metrics, "cells", 0), FmtJ(metrics, "poses", 0), FmtJ(metrics, "avg_dims"),
                  FmtJ(metrics, "compression_ratio", 2, ":1"), FmtJ(metrics, "essential_ratio", 2, ":1"),
                  FmtJ(metrics, "error_per_pixel"), FmtJ(metrics, "psnr_db")});
  for (const PaperTableRow& p : {kPaperCat, kPaperRaccoon})
    rows.push_back({p.name, "-", "-", Fmt(p.avg_dims), Fmt(p.compression_ratio) + ":1",
                    Fmt(p.essential_ratio) + ":1", Fmt(p.error_per_pixel), "-"});
  page.Table({"", "cells", "poses", "avg dims", "compression ratio", "essential ratio", "error per pixel",
              "PSNR (dB)"},
             rows, 0);
  page.Paragraph("Compression ratio: sum 3MN / sum k(M + 3N) over cells (the paper's Eq. 14, inverted). "
                 "Essential ratio: raw cell bytes (the cell images as 24-bit RGB, sum 3MN bytes, the same raw as "
                 "Eq. 14's) / bytes of the model file; over the 4:1:1 YCrCb rows instead (sum MD bytes) it is " +
                 FmtJ(metrics, "essential_ratio_subsampled", 2, ":1") + ". Error per "
                 "pixel: mean |synthesised - real| (0-255) over object pixels and RGB at the captured poses, "
                 "synthesised from the model file as stored; PSNR over the same pixels. The paper stored "
                 "float32 at T = 0.999 and gave no PSNR.");
  summary["table1"] = {{"name", name},
                       {"cells", metrics.value("cells", nlohmann::json())},
                       {"poses", metrics.value("poses", nlohmann::json())},
                       {"avg_dims", metrics.value("avg_dims", nlohmann::json())},
                       {"compression_ratio", metrics.value("compression_ratio", nlohmann::json())},
                       {"essential_ratio", metrics.value("essential_ratio", nlohmann::json())},
                       {"error_per_pixel", metrics.value("error_per_pixel", nlohmann::json())},
                       {"psnr_db", metrics.value("psnr_db", nlohmann::json())}};
}

void AddFigure4(HtmlPage& page, const std::string& dir, const nlohmann::json& spectrum, const nlohmann::json& metrics) {
  page.Heading("Figure 4: eigen ratio and error against the number of dimensions");
  if (spectrum.is_null()) {
    page.Paragraph("Not drawn: the model's metrics hold no \"spectrum\" and rebuilding it was switched off "
                   "(run etex report without --no-spectrum, or compress with the spectrum enabled).");
    return;
  }
  const auto dims = spectrum["dims"].get<std::vector<double>>();
  LineChart ratio;
  ratio.title = "Eigen ratio (Eq. 13), mean over cells";
  ratio.x_label = "dimensions d";
  ratio.y_label = "eigen ratio";
  ratio.series.push_back({"eigen ratio", dims, spectrum["eigen_ratio"].get<std::vector<double>>(), "#1f77b4"});
  if (metrics.contains("eigenratio") && metrics["eigenratio"].is_number()) {
    const double T = metrics["eigenratio"].get<double>();
    ratio.series.push_back({"T = " + Fmt(T, 4), {dims.front(), dims.back()}, {T, T}, "#d62728", true, false});
  }
  ratio.y_min = 0;
  ratio.y_max = 1.02;
  WriteText(dir, "fig4_ratio.svg", LineChartSvg(ratio));
  LineChart err;
  err.title = "Error per value against dimensions";
  err.x_label = "dimensions d";
  err.y_label = "RMS error (0-255)";
  err.series.push_back({"RMS error from the spectrum", dims, spectrum["rms_error"].get<std::vector<double>>(), "#2ca02c"});
  if (metrics.contains("error_per_pixel") && metrics["error_per_pixel"].is_number() && metrics.contains("avg_dims"))
    err.series.push_back({"synthesised images: error per pixel at avg k",
                          {metrics["avg_dims"].get<double>()}, {metrics["error_per_pixel"].get<double>()},
                          "#d62728", false, true});
  WriteText(dir, "fig4_error.svg", LineChartSvg(err));
  page.Image("fig4_ratio.svg", "Eigen ratio: the share of a cell's variance held by its first d eigenvectors, "
                               "averaged over " + FmtJ(spectrum, "cells", 0) + " cells.");
  page.Image("fig4_error.svg",
             "The paper plots the error per pixel of synthesised images; this is the RMS error per value "
             "(0-255) implied by the discarded eigenvalues, sqrt(sum over cells of the eigenvalues beyond d / "
             "sum of M*D), exact for the cells' own samples. At the chosen k of every cell: " +
                 FmtJ(spectrum, "rms_error_at_k", 3) + "; with no eigenvector (mean only): " +
                 FmtJ(spectrum, "rms_error_at_0", 2) + ".");
  if (spectrum.contains("source")) page.Paragraph("Spectrum " + spectrum["source"].get<std::string>() + ".");
}

void AddFigure6(HtmlPage& page, const std::string& dir, const SynthModel& m, const ReportOptions& o, int light,
                nlohmann::json& summary) {
  page.Heading("Figure 6: one cell's G in its first three dimensions");
  const std::size_t c = PickFigure6Cell(m, light);
  if (c == std::numeric_limits<std::size_t>::max()) {
    page.Paragraph("Not drawn: no cell has three or more dimensions.");
    return;
  }
  const ModelCell& cell = m.model.cells[c];
  std::vector<std::pair<double, Eigen::Vector3d>> captured;
  for (std::size_t r = 0; r < cell.poses.size(); ++r)
    captured.push_back({WrapDeg(m.meta.poses[cell.poses[r]].table_angle_deg),
                        cell.basis.G.row(static_cast<Eigen::Index>(r)).head(3).cast<double>().transpose()});
  std::sort(captured.begin(), captured.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  Scatter3d s;
  s.title = "Cell " + std::to_string(cell.cell_id) + ": k = " + std::to_string(cell.basis.k()) + ", " +
            std::to_string(cell.poses.size()) + " poses";
  Scatter3dSeries cap{"captured poses", {}, "#1f4fb4", 's', true};
  for (const auto& p : captured) cap.points.push_back(p.second);
  Scatter3dSeries interp{"interpolated (cubic, every " + Fmt(o.interp_step_deg, 1) + " deg)", {}, "#d62728", '+', false};
  std::vector<float> g;
  for (double a = 0; a < 360 - 1e-9; a += o.interp_step_deg) {
    if (CapturedPoseAt(m, a, light, 1e-6) != std::numeric_limits<std::size_t>::max()) continue;
    const InterpolatedCoefficients ic(m, a, InterpMethod::kCubic, light);
    bool approx = false;
    if (!ic.Row(m, c, g, approx) || approx) continue;
    interp.points.push_back(Eigen::Vector3d(g[0], g[1], g[2]));
  }
  s.series = {cap, interp};
  WriteText(dir, "fig6_cell.svg", Scatter3dSvg(s));
  page.Image("fig6_cell.svg",
             "Squares: the cell's projections G (first three eigenvectors) at the captured poses, joined in "
             "table-angle order; plus marks: coefficients interpolated per eigenvector (cubic) at angles "
             "between them (only where the cell's neighbouring visible poses are close enough to interpolate). "
             "Each axis is scaled to its own range.");
  summary["figure6"] = {{"cell_id", cell.cell_id}, {"k", cell.basis.k()}, {"poses", cell.poses.size()},
                        {"interpolated_points", interp.points.size()}};
}

void AddFrames(HtmlPage& page, const std::string& dir, const SynthModel& m, const std::vector<std::size_t>& poses,
               const std::vector<CellFrame>& frames, const ReportOptions& o, int light, nlohmann::json& summary) {
  page.Heading("Input and synthesised frames");
  ThrowIfError(WritePng((fs::path(dir) / "error_legend.png").string(), HeatLegend(256, 14)));
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(o.frames), frames.size());
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t f = i * frames.size() / n;
    const RgbImage real = LoadFrameImage(frames[f]);
    const SynthImage s = RenderView(m, frames[f].cam_from_world, frames[f].intrinsics,
                                    CapturedPoseCoefficients(poses[f]), RenderOptions{2, o.threads, light});
    const ErrorStats e = CompareImages(real, s, o.background_level);
    const RgbImage heat = ErrorHeatMap(real, s.rgb, o.error_full_scale);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03zu.png", poses[f]);
    ThrowIfError(WritePng((fs::path(dir) / name).string(), SideBySide({&real, &s.rgb, &heat})));
    page.Image(name, "Pose " + std::to_string(poses[f]) + " (" + Fmt(frames[f].table_angle_deg, 1) +
                         " deg): input | synthesised from the model | |error|. Error per pixel " +
                         Fmt(e.ErrorPerPixel(), 3) + ", PSNR " + Fmt(e.PsnrDb(), 2) + " dB.");
    list.push_back({{"pose", poses[f]}, {"error_per_pixel", e.ErrorPerPixel()}, {"psnr_db", e.PsnrDb()}});
  }
  page.Image("error_legend.png", "Error map scale: black 0, red, yellow, white at mean |error| >= " +
                                     Fmt(o.error_full_scale, 0) + " (0-255).");
  summary["frames"] = list;
}

void AddHistogram(HtmlPage& page, const std::string& dir, const SynthModel& m, const std::vector<std::size_t>& poses,
                  const std::vector<CellFrame>& frames, const ReportOptions& o, int light, nlohmann::json& summary) {
  page.Heading("Dimensions per cell");
  const std::vector<std::size_t> top = HighestKCells(m, o.top_fraction, light);
  const int k_top = m.model.cells[top.back()].basis.k();
  std::vector<std::size_t> all;
  int kmax = 0;
  for (std::size_t c = 0; c < m.model.cells.size(); ++c)
    if (CellOfLight(m, c, light)) {
      all.push_back(c);
      kmax = std::max(kmax, m.model.cells[c].basis.k());
    }
  BarChart h;
  h.title = "Histogram of k over " + std::to_string(all.size()) + " cells";
  h.x_label = "k (dimensions kept)";
  h.y_label = "cells";
  h.values.assign(static_cast<std::size_t>(kmax) + 1, 0.0);
  for (std::size_t c : all) h.values[m.model.cells[c].basis.k()] += 1;
  for (int k = 0; k <= kmax; ++k) {
    h.labels.push_back(std::to_string(k));
    h.colours.push_back(k >= k_top ? "#d62728" : "#4c72b0");
  }
  WriteText(dir, "k_histogram.svg", BarChartSvg(h));
  page.Image("k_histogram.svg", "Red: the " + std::to_string(top.size()) + " cells of largest k (k >= " +
                                    std::to_string(k_top) + "), shown on the object below.");

  // Are they the highlights? The peak of a cell's luma over its poses above its median.
  const std::vector<double> peak = LumaPeakOverMedian(m);
  std::set<std::size_t> top_set(top.begin(), top.end());
  double top_sum = 0, rest_sum = 0;
  std::size_t rest_n = 0;
  std::vector<double> sorted;
  for (std::size_t c : all) {
    sorted.push_back(peak[c]);
    if (top_set.count(c)) top_sum += peak[c];
    else rest_sum += peak[c], ++rest_n;
  }
  std::sort(sorted.begin(), sorted.end());
  const double p90 = sorted.empty() ? 0 : sorted[sorted.size() * 9 / 10];
  std::size_t top_above = 0;
  for (std::size_t c : top) top_above += peak[c] > p90;
  const double top_mean = top_sum / static_cast<double>(top.size()), rest_mean = rest_n ? rest_sum / rest_n : 0;

  // The captured view where the most of them have their own row.
  std::vector<std::size_t> seen(frames.size(), 0);
  for (std::size_t c : top)
    for (std::uint32_t p : m.model.cells[c].poses)
      for (std::size_t f = 0; f < poses.size(); ++f)
        if (poses[f] == p) ++seen[f];
  const std::size_t best = static_cast<std::size_t>(std::max_element(seen.begin(), seen.end()) - seen.begin());
  const CellFrame& fr = frames[best];
  const RgbImage real = LoadFrameImage(fr);
  RgbImage marked = real;
  const Eigen::Matrix3d world_from_cam = fr.cam_from_world.linear().transpose();
  const Eigen::Vector3f C = fr.cam_from_world.inverse().translation().cast<float>();
  std::vector<std::uint8_t> is_top(m.model.cells.size(), 0);
  for (std::size_t c : top) is_top[c] = 1;
  const std::vector<std::int32_t>& cell_of_face = m.CellOfFace(light);
  ParallelFor(static_cast<std::size_t>(real.height), o.threads, 8, [&](std::size_t y, int) {
    for (int x = 0; x < real.width; ++x) {
      const Eigen::Vector3f d = (world_from_cam * fr.intrinsics.Unproject(x + 0.5, y + 0.5)).normalized().cast<float>();
      const RayHit hit = m.caster->Intersect(C, d, 0.0f, std::numeric_limits<float>::infinity());
      if (!hit.hit) continue;
      const int c = cell_of_face[hit.face];
      if (c < 0 || !is_top[c]) continue;
      std::uint8_t* p = marked.At(x, static_cast<int>(y));
      // Magenta at 60 %, so the highlight under the mark stays visible.
      p[0] = static_cast<std::uint8_t>(0.4 * p[0] + 0.6 * 255);
      p[1] = static_cast<std::uint8_t>(0.4 * p[1]);
      p[2] = static_cast<std::uint8_t>(0.4 * p[2] + 0.6 * 255);
    }
  });
  ThrowIfError(WritePng((fs::path(dir) / "highest_k.png").string(), SideBySide({&real, &marked})));
  page.Image("highest_k.png", "Pose " + std::to_string(poses[best]) + " (" + Fmt(fr.table_angle_deg, 1) +
                                  " deg), left as captured, right with the cells of largest k in magenta (" +
                                  std::to_string(seen[best]) + " of them have a row at this pose).");
  page.Paragraph("Are they the highlights? A highlight sweeping over a cell makes its brightest pose stand far "
                 "above its median pose. Brightest-minus-median luma over a cell's poses: " + Fmt(top_mean, 1) +
                 " for the cells of largest k, " + Fmt(rest_mean, 1) + " for the other cells; " +
                 std::to_string(top_above) + " of the " + std::to_string(top.size()) +
                 " are above the 90th percentile of all cells (" + Fmt(p90, 1) + ").");
  summary["highest_k"] = {{"cells", top.size()}, {"k_min", k_top}, {"k_max", kmax},
                          {"luma_peak_over_median_top", top_mean}, {"luma_peak_over_median_rest", rest_mean},
                          {"top_above_p90", top_above}, {"pose", poses[best]}};
}

}  // namespace

Status ReportOptions::Check() const {
  if (dataset.empty()) return {Code::kInvalidArgument, "no dataset folder"};
  if (frames < 0 || frames > 32) return {Code::kInvalidArgument, "frames must be in [0, 32]"};
  if (max_dims < 1 || max_dims > 500) return {Code::kInvalidArgument, "max_dims must be in [1, 500]"};
  if (!(interp_step_deg > 0) || interp_step_deg > 90) return {Code::kInvalidArgument, "interp_step_deg must be in (0, 90]"};
  if (!(top_fraction > 0) || top_fraction > 1) return {Code::kInvalidArgument, "top_fraction must be in (0, 1]"};
  if (!(error_full_scale > 0)) return {Code::kInvalidArgument, "error_full_scale must be > 0"};
  if (background_level < 0 || background_level > 254) return {Code::kInvalidArgument, "background_level must be in [0, 254]"};
  if (threads < 0) return {Code::kInvalidArgument, "threads must be >= 0"};
  return Status::Ok();
}

ReportOptions ReportOptions::Resolved() const {
  ReportOptions r = *this;
  if (r.model.empty()) r.model = (fs::path(dataset) / "etex" / "model.etex").string();
  if (r.out.empty()) r.out = (fs::path(dataset) / "etex" / "report").string();
  return r;
}

nlohmann::json RunReport(const ReportOptions& options) {
  const ReportOptions o = options.Resolved();
  ThrowIfError(o.Check());
  if (!fs::is_directory(o.dataset)) throw Error(o.dataset + ": not a capture folder", Code::kNotFound);
  if (!fs::is_regular_file(o.model)) throw Error(o.model + ": no model (etex compress --out writes it)", Code::kNotFound);
  const std::string metrics_path = o.model + ".json";
  if (!fs::is_regular_file(metrics_path))
    throw Error(metrics_path + ": no metrics beside the model (etex compress writes MODEL.json)", Code::kNotFound);
  nlohmann::json metrics;
  ThrowIfError(ReadJsonFile(metrics_path, metrics));
  if (!metrics.is_object()) throw Error(metrics_path + ": not a JSON object", Code::kDataLoss);

  std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(o.model), o.mesh);
  const int light = m->lights().empty() ? -1 : m->lights()[0];
  std::vector<std::size_t> poses;
  std::vector<CellFrame> frames;
  for (std::size_t p = 0; p < m->meta.poses.size(); ++p) {
    CellFrame f = m->meta.poses[p];
    if (m->lights().size() > 1 && f.light_id != light) continue;
    f.image_path = (fs::path(o.dataset) / f.file).string();
    poses.push_back(p);
    frames.push_back(std::move(f));
  }
  if (frames.empty()) throw Error(o.model + ": the model has no poses", Code::kDataLoss);
  fs::create_directories(o.out);

  nlohmann::json summary;
  summary["dataset"] = o.dataset;
  summary["model"] = o.model;
  HtmlPage page("EigenRig report: " + fs::path(o.dataset).lexically_normal().filename().string());
  page.Paragraph("Capture " + o.dataset + ", model " + o.model + " (" + std::to_string(m->model.cells.size()) +
                 " cells, " + std::to_string(m->meta.poses.size()) + " poses), mesh " + m->meta.mesh_path + ".");
  AddTable(page, metrics, summary);

  nlohmann::json spectrum;
  if (metrics.contains("spectrum") && metrics["spectrum"].is_object()) {
    spectrum = metrics["spectrum"];
    spectrum["source"] = "from the model's metrics (etex compress)";
  } else if (o.recompute_spectrum) {
    spectrum = RebuildSpectrum(*m, frames, o.max_dims, o.threads);
  }
  AddFigure4(page, o.out, spectrum, metrics);
  summary["spectrum"] = spectrum;
  AddFigure6(page, o.out, *m, o, light, summary);
  if (o.frames > 0) AddFrames(page, o.out, *m, poses, frames, o, light, summary);
  AddHistogram(page, o.out, *m, poses, frames, o, light, summary);
  page.Write(o.out);
  summary["page"] = (fs::path(o.out) / "index.html").string();
  summary["files"] = page.files();
  ThrowIfError(WriteFileAtomic((fs::path(o.out) / "report.json").string(), summary.dump(2)));
  return summary;
}

}  // namespace er
