// Cells, compression and synthesis on a small simulated capture (hal/sim, true mesh and poses).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/atomic_file.h"
#include "common/dataset.h"
#include "common/frame_tag.h"
#include "common/poses.h"
#include "host/eigen/synthetic_cells.h"
#include "host/synth/compress_job.h"
#include "host/synth/image_error.h"
#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"
#include "sim_capture.h"

namespace er {
namespace {

FrameLoader Loader(const test::SimCapture& c) {
  return [&c](std::size_t i) { return c.images[i]; };
}

// Low-rank imputation recovers removed entries of a rank-2 cell far better than the column mean.
TEST(Impute, LowRankRecoversMissingEntries) {
  const Eigen::MatrixXf truth = MakeLowRankCell(40, 60, 2, 5);
  std::mt19937 rng(3);
  std::vector<std::uint8_t> missing(40 * 60, 0);
  for (auto& m : missing) m = rng() % 10 == 0;
  EigenOptions eo;
  eo.eigenratio = 0.9999;
  auto err = [&](int iters) {
    Eigen::MatrixXf X = truth;
    for (int r = 0; r < 40; ++r)
      for (int c = 0; c < 60; ++c)
        if (missing[r * 60 + c]) X(r, c) = -1000;  // must be overwritten
    const std::size_t n = ImputeMissing(X, missing, 40, iters, eo);
    double e = 0;
    for (int r = 0; r < 40; ++r)
      for (int c = 0; c < 60; ++c)
        if (missing[r * 60 + c]) e += std::abs(X(r, c) - truth(r, c));
    return e / static_cast<double>(n);
  };
  const double mean_fill = err(0), low_rank = err(30);
  EXPECT_GT(mean_fill, 1.0);
  EXPECT_LT(low_rank, 0.05 * mean_fill);
  EXPECT_LT(low_rank, 0.2);
}

TEST(SimCells, RowsOnlyWhereTheTriangleFacesTheCamera) {
  const test::SimCapture& c = test::SmallSimCapture();
  const TriMesh& mesh = c.scene->Mesh();
  std::unique_ptr<RayCaster> caster;
  ASSERT_TRUE(RayCaster::Create(mesh, caster).ok());
  CellOptions o;
  o.cell_size = CellSizeMode::kAdaptive;
  o.progress_every = 0;
  const TriangleSizes sizes = MeasureTriangles(mesh, c.frames);
  const std::vector<int> sides = CellSides(sizes, o, nullptr);
  auto build = [&](double min_visible, std::vector<CellInput>* keep) {
    CellOptions oo = o;
    oo.min_visible = min_visible;
    CellBuildStats st;
    BuildCells(mesh, *caster, c.frames, Loader(c), sides, oo, EigenOptions{},
               [&](std::vector<CellInput>& b) {
                 if (keep) for (auto& in : b) keep->push_back(std::move(in));
               }, st);
    return st;
  };
  std::vector<CellInput> cells;
  const CellBuildStats st = build(0.3, &cells);
  ASSERT_GT(st.cells, 1000u);
  EXPECT_GT(st.rows_partial, 0u);  // the cat occludes itself
  for (const CellInput& in : cells) {
    const Eigen::Vector3i& f = mesh.faces[in.cell_id];
    const Eigen::Vector3f v0 = mesh.vertices[f[0]];
    const Eigen::Vector3f n = (mesh.vertices[f[1]] - v0).cross(mesh.vertices[f[2]] - v0);
    for (std::uint32_t p : in.poses) {
      const Eigen::Vector3f C = c.frames[p].cam_from_world.inverse().translation().cast<float>();
      ASSERT_GT(n.dot(C - v0), 0) << "cell " << in.cell_id << " has a row at pose " << p;
    }
    ASSERT_EQ(in.X.cols(), (CellLayout{sides[in.cell_id], ChromaLayout::k411}.dims()));
    ASSERT_GE(in.X.minCoeff(), 0.0f);
    ASSERT_LE(in.X.maxCoeff(), 255.0f);
  }
  // Only fully visible rows: no imputation, more rows dropped, fewer rows.
  const CellBuildStats full = build(1.0, nullptr);
  EXPECT_EQ(full.rows_partial, 0u);
  EXPECT_GT(full.rows_dropped, st.rows_dropped);
  EXPECT_EQ(full.rows + full.rows_dropped, st.rows + st.rows_dropped);
}

nlohmann::json Compress(const test::SimCapture& c, const std::string& out, double T, const std::string& quant,
                        CellSizeMode mode = CellSizeMode::kFixed, double texel_px = 1.0,
                        ChromaLayout chroma = ChromaLayout::k411, const ChartOptions* chart = nullptr) {
  CompressJobOptions o;
  if (chart) o.cells.chart = *chart;
  o.cells.chroma = chroma;
  o.cells.texel_px = texel_px;
  o.out = out;
  o.compress.eigen.eigenratio = T;
  o.write.encoding = ParseModelEncoding(quant);
  o.cells.cell_size = mode;
  o.cells.progress_every = 0;
  // The sim's mesh lives in memory; the model records a file, so write it.
  const std::string mesh_path = out + ".mesh.ply";
  EXPECT_TRUE(WriteMeshPly(mesh_path, c.scene->Mesh()).ok());
  return RunCompressJob(c.scene->Mesh(), mesh_path, c.frames, Loader(c), o);
}

// Synthesis at the captured poses from the model file matches the input images. The bounds: at
// 160x120 the cat's triangles are ~1.4 px and its paint has detail at the pixel scale, so the
// two resamplings (image -> texels -> pixels) blur it; the camera's noise (sigma 0.8, E|n| 0.64)
// stays in the real image; silhouette pixels are ~10 % of the object at this size and err ~10
// each. Measured: exact cells (T = 1) 2.65, T = 0.999 3.08 (8 poses), q8 3.09. A wrong texel
// order, a swapped chroma band or another pose's row gives 8 and more.
TEST(SimSynthesis, CapturedPosesMatchTheInput) {
  const test::SimCapture& c = test::SmallSimCapture();
  test::TempFolder tmp;
  const nlohmann::json j = Compress(c, tmp.path() + "/m.etex", 0.999, "f32", CellSizeMode::kFixed, 0.5);
  const nlohmann::json exact = Compress(c, tmp.path() + "/e.etex", 1.0, "f32", CellSizeMode::kFixed, 0.5);
  const nlohmann::json coarse = Compress(c, tmp.path() + "/c.etex", 0.999, "f32", CellSizeMode::kFixed, 1.0);
  const nlohmann::json q8 = Compress(c, tmp.path() + "/q.etex", 0.999, "q8", CellSizeMode::kFixed, 0.5);
  std::printf("error per pixel: T=0.999 %.3f (interior %.3f), T=1 %.3f, S=%d: %.3f, q8 %.3f; PSNR %.2f dB\n",
              j["error_per_pixel"].get<double>(), j["error_breakdown"]["interior_error"].get<double>(),
              exact["error_per_pixel"].get<double>(), coarse["cell_side_max"].get<int>(),
              coarse["error_per_pixel"].get<double>(), q8["error_per_pixel"].get<double>(), j["psnr_db"].get<double>());
  EXPECT_LT(exact["error_per_pixel"].get<double>(), 3.2);
  EXPECT_LT(j["error_per_pixel"].get<double>(), 3.6);
  EXPECT_LT(j["error_per_pixel"].get<double>(), exact["error_per_pixel"].get<double>() + 0.7);
  EXPECT_LE(exact["error_per_pixel"].get<double>(), j["error_per_pixel"].get<double>() + 0.02);
  EXPECT_LT(q8["error_per_pixel"].get<double>(), j["error_per_pixel"].get<double>() + 0.2);
  EXPECT_GT(j["psnr_db"].get<double>(), 28.0);
  EXPECT_GT(q8["essential_ratio"].get<double>(), j["essential_ratio"].get<double>());

  // The synthesised image itself: against the input, pixel by pixel, on the object.
  std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(tmp.path() + "/m.etex"), c.scene->Mesh());
  const SynthImage s = RenderView(*m, c.frames[3].cam_from_world, c.frames[3].intrinsics, CapturedPoseCoefficients(3));
  const ErrorStats e = CompareImages(c.images[3], s);
  EXPECT_GT(e.pixels, 2000u);
  EXPECT_LT(e.ErrorPerPixel(), 3.6);
  // Another pose's coefficients give a clearly worse picture (the rows are per pose).
  const SynthImage wrong = RenderView(*m, c.frames[3].cam_from_world, c.frames[3].intrinsics, CapturedPoseCoefficients(4));
  EXPECT_GT(CompareImages(c.images[3], wrong).ErrorPerPixel(), e.ErrorPerPixel() + 3.0);
}

// Chart cells: one eigenspace per chart of triangles, a cubic texel grid across their edges. At
// 160x120 the paint has detail at the pixel scale and chart texels are near the pixels' spacing
// (triangle cells oversample each ~1.4 px triangle with a fixed side from the largest), so the
// resampling costs more here. Measured: 3 912 charts against 48 939 triangle cells, T = 0.999 f32
// 2.519 against 2.303; T = 1 2.291, texels of 0.3 px 1.586. A model whose meta grows other charts
// is refused, not drawn with the wrong texels.
TEST(SimSynthesis, ChartCellsMatchTheInput) {
  const test::SimCapture& c = test::SmallSimCapture();
  test::TempFolder tmp;
  ChartOptions g;  // session 8's charts: a stored gutter, no rim (ChartRimReadsTheNeighbourChartAtNoCost has the rim)
  g.gutter = 0.8;
  g.rim = 0;
  const ChromaLayout k411 = ChromaLayout::k411;
  const nlohmann::json tri = Compress(c, tmp.path() + "/t.etex", 0.999, "f32", CellSizeMode::kFixed, 0.5);
  const nlohmann::json j = Compress(c, tmp.path() + "/c.etex", 0.999, "f32", CellSizeMode::kChart, 0.5, k411, &g);
  const nlohmann::json exact = Compress(c, tmp.path() + "/x.etex", 1.0, "f32", CellSizeMode::kChart, 0.5, k411, &g);
  const nlohmann::json fine = Compress(c, tmp.path() + "/f.etex", 1.0, "f32", CellSizeMode::kChart, 0.3, k411, &g);
  std::printf("chart cells: %d cells, k %.2f, error per pixel %.3f, T = 1: %.3f, texel 0.3 px: %.3f "
              "(triangle cells: %d, %.3f)\n",
              j["cells"].get<int>(), j["avg_dims"].get<double>(), j["error_per_pixel"].get<double>(),
              exact["error_per_pixel"].get<double>(), fine["error_per_pixel"].get<double>(), tri["cells"].get<int>(),
              tri["error_per_pixel"].get<double>());
  EXPECT_EQ(j["cell_size"], "chart");
  EXPECT_LT(j["cells"].get<int>(), tri["cells"].get<int>() / 4);
  EXPECT_LT(j["error_per_pixel"].get<double>(), tri["error_per_pixel"].get<double>() + 0.3);
  EXPECT_GT(j["psnr_db"].get<double>(), 28.0);

  std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(tmp.path() + "/c.etex"), c.scene->Mesh());
  ASSERT_TRUE(m->atlas);
  const SynthImage s = RenderView(*m, c.frames[2].cam_from_world, c.frames[2].intrinsics, CapturedPoseCoefficients(2));
  const ErrorStats e = CompareImages(c.images[2], s);
  EXPECT_GT(e.pixels, 2000u);
  EXPECT_LT(e.ErrorPerPixel(), 3.6);
  const SynthImage wrong = RenderView(*m, c.frames[2].cam_from_world, c.frames[2].intrinsics, CapturedPoseCoefficients(3));
  EXPECT_GT(CompareImages(c.images[2], wrong).ErrorPerPixel(), e.ErrorPerPixel() + 3.0);

  // A model from before the rim (no "rim" in its meta) opens as one without a rim.
  Model old = ReadModel(tmp.path() + "/c.etex");
  old.meta["cell_size"]["chart"].erase("rim");
  const std::unique_ptr<SynthModel> o = SynthModel::Open(std::move(old), c.scene->Mesh());
  for (const Chart& ch : o->atlas->charts) ASSERT_TRUE(ch.rim.empty());

  Model other = ReadModel(tmp.path() + "/c.etex");
  other.meta["cell_size"]["chart"]["max_faces"] = 3;
  try {
    SynthModel::Open(std::move(other), c.scene->Mesh());
    ADD_FAILURE() << "a model whose charts differ from its cells opened";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("chart"), std::string::npos) << err.what();
  }
}

// The chart rim (ChartOptions::rim): without a gutter, a chart's filter at its rim reads the
// neighbouring chart's texels instead of stretching its own, so the same stored texels (the same
// model, byte for byte but the meta's rim) give a better picture. Measured at 160 x 120, texels of
// 0.5 px: gutter 0 without a rim 3.172, with a rim of 2 2.718 (1 405 571 bytes each).
TEST(SimSynthesis, ChartRimReadsTheNeighbourChartAtNoCost) {
  const test::SimCapture& c = test::SmallSimCapture();
  test::TempFolder tmp;
  ChartOptions bare, rim;
  bare.gutter = rim.gutter = 0;
  bare.rim = 0;
  rim.rim = 2;
  const nlohmann::json a = Compress(c, tmp.path() + "/a.etex", 0.999, "f32", CellSizeMode::kChart, 0.5,
                                    ChromaLayout::k411, &bare);
  const nlohmann::json b = Compress(c, tmp.path() + "/b.etex", 0.999, "f32", CellSizeMode::kChart, 0.5,
                                    ChromaLayout::k411, &rim);
  std::printf("chart cells, gutter 0: error per pixel %.3f without a rim, %.3f with a rim of 2 (%.0f and %.0f bytes)\n",
              a["error_per_pixel"].get<double>(), b["error_per_pixel"].get<double>(), a["model_bytes"].get<double>(),
              b["model_bytes"].get<double>());
  EXPECT_EQ(a["cells"], b["cells"]);
  EXPECT_EQ(a["avg_dims"], b["avg_dims"]);
  EXPECT_NEAR(a["model_bytes"].get<double>(), b["model_bytes"].get<double>(), 8.0) << "the rim stores nothing";
  EXPECT_LT(b["error_per_pixel"].get<double>(), a["error_per_pixel"].get<double>() - 0.2);
  // The rim is regrown from the meta: a model read back draws as compress measured it.
  std::unique_ptr<SynthModel> m = SynthModel::Open(ReadModel(tmp.path() + "/b.etex"), c.scene->Mesh());
  std::size_t rim_texels = 0;
  for (const Chart& ch : m->atlas->charts) rim_texels += ch.rim.size();
  EXPECT_GT(rim_texels, 1000u);
}

const char* kKeys[] = {"cells", "poses", "avg_dims", "compression_ratio", "essential_ratio",
                       "error_per_pixel", "psnr_db", "seconds"};

TEST(SimCompress, JsonHasEveryKey) {
  const test::SimCapture& c = test::SmallSimCapture();
  test::TempFolder tmp;
  const nlohmann::json j = Compress(c, tmp.path() + "/m.etex", 0.999, "q8");
  for (const char* k : kKeys) {
    ASSERT_TRUE(j.contains(k)) << k;
    EXPECT_TRUE(j[k].is_number()) << k;
  }
  EXPECT_EQ(j["poses"].get<int>(), static_cast<int>(c.frames.size()));
  EXPECT_GT(j["cells"].get<int>(), 1000);
  EXPECT_GT(j["compression_ratio"].get<double>(), 1.0);
  EXPECT_GT(j["peak_rss_mb"].get<double>(), 0.0);
}

// essential_ratio's raw is the cell images as 24-bit RGB (sum 3MN, Eq. 14's numerator): the same
// input whatever the chroma layout, so 4:1:1 counts as compression. The subsampled figure is
// over the rows as decomposed, which 4:1:1 makes smaller.
TEST(SimCompress, EssentialRatioRawIsTheRgbCells) {
  const test::SimCapture& c = test::SmallSimCapture();
  test::TempFolder tmp;
  const nlohmann::json a = Compress(c, tmp.path() + "/a.etex", 0.999, "q8");
  const nlohmann::json b =
      Compress(c, tmp.path() + "/b.etex", 0.999, "q8", CellSizeMode::kFixed, 1.0, ChromaLayout::k444);
  const double side = a["cell_side_max"].get<double>(), n3 = 3.0 * side * (side + 1) / 2;
  EXPECT_DOUBLE_EQ(a["raw_cell_bytes"].get<double>(), n3 * a["rows"].get<double>());
  EXPECT_DOUBLE_EQ(a["raw_cell_bytes"].get<double>(), b["raw_cell_bytes"].get<double>());
  EXPECT_DOUBLE_EQ(b["subsampled_cell_bytes"].get<double>(), b["raw_cell_bytes"].get<double>());
  EXPECT_LT(a["subsampled_cell_bytes"].get<double>(), 0.7 * a["raw_cell_bytes"].get<double>());
  for (const nlohmann::json* j : {&a, &b}) {
    const double bytes = (*j)["model_bytes"].get<double>();
    EXPECT_DOUBLE_EQ((*j)["essential_ratio"].get<double>(), (*j)["raw_cell_bytes"].get<double>() / bytes);
    EXPECT_DOUBLE_EQ((*j)["essential_ratio_subsampled"].get<double>(),
                     (*j)["subsampled_cell_bytes"].get<double>() / bytes);
  }
}

// The etex binary end to end on the capture written as a dataset folder.
TEST(SimCompress, EtexCommandPrintsTheJson) {
  const std::string etex = std::string(ER_BIN_DIR) + "/etex";
  if (!std::filesystem::exists(etex)) GTEST_SKIP() << etex << " not built";
  const test::SimCapture& c = test::SmallSimCapture();
  test::TempFolder tmp;
  const std::string ds = tmp.path() + "/capture";
  std::filesystem::create_directories(ds + "/colour");
  std::filesystem::create_directories(ds + "/ground_truth");
  ASSERT_TRUE(WriteFileAtomic(ds + "/capture.json", std::string(R"({"session_id": "t", "status": "complete"})")).ok());
  std::string tags;
  PosesFile poses;
  for (const CellFrame& f : c.frames) {
    FrameTag t;
    t.session_id = "t";
    t.seq = f.seq;
    t.pass = Pass::kColour;
    t.light_id = 0;
    t.width = f.intrinsics.width;
    t.height = f.intrinsics.height;
    t.pixel_format = "RGB24";
    ASSERT_TRUE(WritePng(ds + "/" + FrameFileName(t), c.images[&f - c.frames.data()]).ok());
    tags += t.ToJson().dump() + "\n";
    FramePose p;
    p.seq = f.seq;
    p.file = FrameFileName(t);
    p.light_id = 0;
    p.table_angle_deg = f.table_angle_deg;
    p.cam_from_world = f.cam_from_world;
    p.intrinsics = f.intrinsics;
    poses.frames.push_back(p);
  }
  ASSERT_TRUE(WriteFileAtomic(ds + "/tags.jsonl", tags).ok());
  ASSERT_TRUE(WritePoses(ds + "/ground_truth/poses.json", poses).ok());
  ASSERT_TRUE(WriteMeshPly(ds + "/ground_truth/mesh.ply", c.scene->Mesh()).ok());
  const std::string out = tmp.path() + "/out.json";
  const std::string cmd = etex + " compress " + ds + " --mesh " + ds + "/ground_truth/mesh.ply --poses " + ds +
                          "/ground_truth/poses.json --out " + tmp.path() + "/m.etex --json --log-level warn > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* k : kKeys) EXPECT_TRUE(j.contains(k) && j[k].is_number()) << k;
  const std::string png = tmp.path() + "/s.png";
  ASSERT_EQ(std::system((etex + " synth " + tmp.path() + "/m.etex --frame 2 --out " + png + " --background transparent").c_str()), 0);
  EXPECT_TRUE(std::filesystem::exists(png));
}

}  // namespace
}  // namespace er
