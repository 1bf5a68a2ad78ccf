// etex report's writers (SVG charts, the HTML page) and the whole report on a small simulated
// capture: every picture the page names exists, and the refusals.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "common/atomic_file.h"
#include "host/report/error_map.h"
#include "host/report/html_page.h"
#include "host/report/report_job.h"
#include "host/report/svg_plot.h"
#include "host/synth/compress_job.h"
#include "tests/cells/sim_capture.h"

namespace er {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every src="..." of the page.
std::vector<std::string> Sources(const std::string& html) {
  std::vector<std::string> out;
  const std::regex src("src=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1]);
  return out;
}

TEST(ReportSvg, ChartsAreOneClosedSvgWithTheirData) {
  LineChart c;
  c.title = "a < b & c";
  c.series.push_back({"s", {1, 2, 3}, {0.5, 0.9, 1.0}});
  const std::string svg = LineChartSvg(c);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  EXPECT_NE(svg.find("a &lt; b &amp; c"), std::string::npos);
  EXPECT_EQ(svg.find("a < b"), std::string::npos);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  BarChart b;
  b.labels = {"0", "1", "2"};
  b.values = {3, 0, 7};
  const std::string bars = BarChartSvg(b);
  std::size_t n = 0;
  for (std::size_t p = bars.find("</title></rect>"); p != std::string::npos; p = bars.find("</title></rect>", p + 1)) ++n;
  EXPECT_EQ(n, 3u);
  Scatter3d s;
  s.series.push_back({"g", {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 2, 3)}, "#000", '+'});
  EXPECT_NE(Scatter3dSvg(s).find("<path"), std::string::npos);
}

TEST(ReportPage, NamesOnlyFilesThatExist) {
  test::TempFolder tmp;
  ASSERT_TRUE(WriteFileAtomic(tmp.path() + "/a.svg", LineChartSvg(LineChart{})).ok());
  RgbImage img;
  img.width = 4, img.height = 3;
  img.data.assign(36, 100);
  ASSERT_TRUE(WritePng(tmp.path() + "/b.png", SideBySide({&img, &img})).ok());
  HtmlPage page("t");
  page.Image("a.svg", "a");
  page.Image("b.png", "b");
  page.Paragraph("<script>");
  page.Write(tmp.path());
  const std::string html = ReadAll(tmp.path() + "/index.html");
  EXPECT_EQ(html.find("<script>"), std::string::npos);
  const auto src = Sources(html);
  ASSERT_EQ(src.size(), 2u);
  for (const auto& s : src) EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/" + s)) << s;
  HtmlPage bad("t");
  bad.Image("missing.png", "x");
  EXPECT_THROW(bad.Write(tmp.path()), Error);
  HtmlPage outside("t");
  outside.Image("../a.svg", "x");
  EXPECT_THROW(outside.Write(tmp.path()), Error);
}

TEST(ReportPage, ErrorMapIsZeroWhereImagesAgree) {
  RgbImage a;
  a.width = 2, a.height = 1;
  a.data = {10, 10, 10, 200, 200, 200};
  RgbImage b = a;
  b.data[3] = b.data[4] = b.data[5] = 176;  // |error| 24 = full scale
  const RgbImage h = ErrorHeatMap(a, b, 24.0);
  EXPECT_EQ(h.data[0] + h.data[1] + h.data[2], 0);
  EXPECT_EQ(h.data[3], 255);
  EXPECT_EQ(h.data[4], 255);
  EXPECT_EQ(h.data[5], 255);
  b.width = 1;
  EXPECT_THROW(ErrorHeatMap(a, b), Error);
}

// A capture folder (images by file name) and a model with its MODEL.json, as etex compress leaves.
struct ReportFixture {
  test::TempFolder tmp;
  std::string ds, model;
  nlohmann::json metrics, stored_spectrum;
  explicit ReportFixture(bool with_spectrum) {
    const test::SimCapture& c = test::SmallSimCapture(24, 15.0);
    ds = tmp.path() + "/capture";
    std::filesystem::create_directories(ds + "/colour");
    std::vector<CellFrame> frames = c.frames;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "colour/%06zu.png", i);
      frames[i].file = name;
      EXPECT_TRUE(WritePng(ds + "/" + name, c.images[i]).ok());
    }
    const std::string mesh = tmp.path() + "/mesh.ply";
    EXPECT_TRUE(WriteMeshPly(mesh, c.scene->Mesh()).ok());
    CompressJobOptions o;
    o.out = model = tmp.path() + "/m.etex";
    o.cells.progress_every = 0;
    o.compress.threads = o.cells.threads = 2;
    metrics = RunCompressJob(c.scene->Mesh(), mesh, frames, [&](std::size_t i) { return c.images[i]; }, o);
    stored_spectrum = metrics.value("spectrum", nlohmann::json());
    if (!with_spectrum) metrics.erase("spectrum");
    EXPECT_TRUE(WriteFileAtomic(model + ".json", metrics.dump()).ok());
  }
};

TEST(Report, WritesAPageWhosePicturesAllExist) {
  ReportFixture f(false);  // the spectrum is rebuilt from the capture
  ReportOptions o;
  o.dataset = f.ds;
  o.model = f.model;
  o.out = f.tmp.path() + "/report";
  o.frames = 2;
  o.threads = 2;
  o.interp_step_deg = 5;
  const nlohmann::json s = RunReport(o);
  const std::string html = ReadAll(o.out + "/index.html");
  const auto src = Sources(html);
  EXPECT_GE(src.size(), 7u);  // 2 figure-4 charts, figure 6, 2 frames, legend, histogram, highest k
  std::set<std::string> listed(src.begin(), src.end());
  for (const auto& p : std::filesystem::directory_iterator(o.out)) {
    const std::string name = p.path().filename().string();
    if (name == "index.html" || name == "report.json") continue;
    EXPECT_TRUE(listed.count(name)) << name << " written but not on the page";
  }
  for (const auto& p : src) EXPECT_TRUE(std::filesystem::is_regular_file(o.out + "/" + p)) << p;
  EXPECT_NE(html.find("raccoon"), std::string::npos);
  EXPECT_NE(html.find("18.20"), std::string::npos);
  EXPECT_DOUBLE_EQ(s["table1"]["avg_dims"].get<double>(), f.metrics["avg_dims"].get<double>());
  // The rebuilt spectrum: ratio non-decreasing, at most 1, error non-increasing.
  const auto ratio = s["spectrum"]["eigen_ratio"].get<std::vector<double>>();
  const auto err = s["spectrum"]["rms_error"].get<std::vector<double>>();
  ASSERT_EQ(ratio.size(), 30u);
  EXPECT_GT(s["spectrum"]["cells"].get<int>(), 1000);
  for (std::size_t d = 1; d < ratio.size(); ++d) {
    EXPECT_GE(ratio[d] + 1e-12, ratio[d - 1]);
    EXPECT_LE(err[d], err[d - 1] + 1e-12);
  }
  EXPECT_LE(ratio.back(), 1.0 + 1e-9);
  EXPECT_GT(s["figure6"]["interpolated_points"].get<int>(), 0);
  // What etex compress stored (first 30 eigenvalues and the trace per cell, summed batch by
  // batch) is the spectrum the report rebuilds from the whole eigenvalue lists.
  ASSERT_TRUE(f.stored_spectrum.is_object());
  EXPECT_EQ(f.stored_spectrum["cells"].get<int>(), s["spectrum"]["cells"].get<int>());
  EXPECT_EQ(f.stored_spectrum["cells_skipped"].get<int>(), 0);
  const auto stored_ratio = f.stored_spectrum["eigen_ratio"].get<std::vector<double>>();
  const auto stored_err = f.stored_spectrum["rms_error"].get<std::vector<double>>();
  ASSERT_EQ(stored_ratio.size(), ratio.size());
  for (std::size_t d = 0; d < ratio.size(); ++d) {
    EXPECT_NEAR(stored_ratio[d], ratio[d], 1e-6) << d;
    EXPECT_NEAR(stored_err[d], err[d], 1e-4 * (1 + err[d])) << d;
  }
}

TEST(Report, UsesTheSpectrumStoredByCompress) {
  ReportFixture f(true);
  ReportOptions o;
  o.dataset = f.ds;
  o.model = f.model;
  o.out = f.tmp.path() + "/report";
  o.frames = 0;
  o.threads = 2;
  o.recompute_spectrum = false;  // the stored one must be drawn without it
  const nlohmann::json s = RunReport(o);
  ASSERT_TRUE(s["spectrum"].is_object());
  EXPECT_NE(s["spectrum"]["source"].get<std::string>().find("etex compress"), std::string::npos);
  EXPECT_EQ(s["spectrum"]["eigen_ratio"], f.stored_spectrum["eigen_ratio"]);
  EXPECT_EQ(ReadAll(o.out + "/index.html").find("Not drawn: the model's metrics hold no"), std::string::npos);
}

TEST(Report, Refusals) {
  test::TempFolder tmp;
  ReportOptions o;
  o.dataset = tmp.path();
  EXPECT_THROW(RunReport(o), Error);  // no DATASET/etex/model.etex
  ASSERT_TRUE(WriteFileAtomic(tmp.path() + "/m.etex", std::string("x")).ok());
  o.model = tmp.path() + "/m.etex";
  try {
    RunReport(o);
    ADD_FAILURE() << "a model without MODEL.json was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), Code::kNotFound);
    EXPECT_NE(std::string(e.what()).find("m.etex.json"), std::string::npos) << e.what();
  }
  o.frames = -1;
  EXPECT_FALSE(o.Check().ok());
  o.frames = 2;
  o.top_fraction = 0;
  EXPECT_FALSE(o.Check().ok());
  ReportOptions defaults;
  defaults.dataset = tmp.path();
  EXPECT_EQ(defaults.Resolved().out, tmp.path() + "/etex/report");
  EXPECT_EQ(defaults.Resolved().model, tmp.path() + "/etex/model.etex");
}

}  // namespace
}  // namespace er
