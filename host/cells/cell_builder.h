#pragma once
// Cells from colour frames (the paper's section 2.2): every triangle seen in a frame is warped
// into its normalised cell and the cell's row for that pose is appended; the rows of one cell
// over all poses form its M x D matrix. Streams frame by frame into compact per-cell
// accumulators (16-bit fixed point), and when the rows of every triangle would not fit the
// memory budget, takes several passes over the frames, each for a range of triangles.
//
// Visibility: a texel is sampled in a frame only when its triangle faces the camera and the ray
// from the camera centre to the texel's 3D point meets nothing before it (Embree occlusion ray).
// Filtering: each texel is the bilinear image value at its projection when a texel step is at
// most a pixel; when it spans more (coarse adaptive cells), the mean of n x n bilinear
// sub-samples over the texel's footprint, n = ceil(texel step in pixels), n <= 4.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "common/image_io.h"
#include "common/mesh.h"
#include "common/raycast/ray_caster.h"
#include "host/cells/cell_frames.h"
#include "host/cells/cell_layout.h"
#include "host/cells/cell_options.h"
#include "host/cells/chart_atlas.h"
#include "host/eigen/cell_eigen.h"
#include "host/eigen/compress_cells.h"

namespace er {

struct CellBuildStats {
  std::size_t triangles = 0;
  std::size_t cells = 0;              // triangles with at least one row
  std::size_t rows = 0;               // sum of M
  std::size_t rows_partial = 0;       // rows with some texels occluded (imputed)
  std::size_t rows_dropped = 0;       // front-facing poses below min_visible: no row
  std::size_t values = 0;             // sum of M * D
  std::size_t texels_imputed = 0;
  double max_edge_px = 0;             // largest projected edge over all triangles and frames
  int fixed_side = 0;                 // S of the fixed mode (largest S in adaptive mode)
  double avg_side = 0;                // mean S over cells
  int passes = 0;                     // passes over the frames
  double seconds_warp = 0, seconds_impute = 0;
};

// Per-triangle result of the geometric pre-pass.
struct TriangleSizes {
  std::vector<float> max_edge_px;       // over frames where the triangle faces the camera
  std::vector<std::uint16_t> facing;    // frames where it faces the camera, inside the image
  std::vector<float> max_px_per_m;      // largest pixels per metre along any edge, over those frames
};
TriangleSizes MeasureTriangles(const TriMesh& mesh, std::span<const CellFrame> frames);

// S per triangle under the options.
std::vector<int> CellSides(const TriangleSizes& sizes, const CellOptions& options, double* max_edge);

// Receives finished cells (X filled, occluded values imputed), a batch at a time; cell_id is the
// triangle index and `sides[cell_id]` its S.
using CellSink = std::function<void(std::vector<CellInput>& batch)>;
// Loads frame i's image (LoadFrameImage for a capture; tests hand in images directly).
using FrameLoader = std::function<RgbImage(std::size_t frame)>;

// Builds every cell and hands them to `sink`. `impute` holds the eigen options the low-rank
// imputation uses (the compression's own, so the filled values lie in the cell's eigenspace).
// Row m of a cell's X belongs to frame index poses[m] (index into `frames`).
void BuildCells(const TriMesh& mesh, const RayCaster& caster, std::span<const CellFrame> frames,
                const FrameLoader& load, const std::vector<int>& sides, const CellOptions& options,
                const EigenOptions& impute, const CellSink& sink, CellBuildStats& stats);

// The same with one cell per chart of `atlas` (cell_id = chart index).
void BuildChartCells(const TriMesh& mesh, const RayCaster& caster, std::span<const CellFrame> frames,
                     const FrameLoader& load, const ChartAtlas& atlas, const CellOptions& options,
                     const EigenOptions& impute, const CellSink& sink, CellBuildStats& stats);

// Texel visibility and values of one triangle in one frame, for the tests and the builder:
// fills `row` (D values, 0..255) and `known` (D flags: texel visible / block has a visible
// texel); returns the count of visible texels, or -1 when the triangle faces away from the
// camera or lies outside the image. With `coverage` (coverage_mask.h, the frame's W x H), image
// samples next to the silhouette are un-mixed from the background (SampleBilinearCovered).
int WarpTriangle(const TriMesh& mesh, const RayCaster& caster, int face, const CellLayout& layout,
                 const CellFrame& frame, const RgbImage& image, std::vector<float>& row,
                 std::vector<std::uint8_t>& known, const std::vector<float>* coverage = nullptr);

// The same for one chart (chart_atlas.h): a texel is sampled when its triangle faces the camera
// and the ray to its surface point is clear; the value is the bicubic image sample there.
int WarpChart(const TriMesh& mesh, const RayCaster& caster, const Chart& chart, const CellFrame& frame,
              const RgbImage& image, std::vector<float>& row, std::vector<std::uint8_t>& known,
              const std::vector<float>* coverage = nullptr);

// Fills the entries of X flagged in `missing` (M x D, row-major flags): first each column's mean
// over its known entries (or the row's band mean); then (iters > 0) each partial row is projected
// onto the cell's eigenspace from its known values and its missing ones read off: the space of
// the complete rows when they are the majority, else of all rows, refined over `iters` rounds.
// Returns the number of filled entries.
std::size_t ImputeMissing(Eigen::MatrixXf& X, const std::vector<std::uint8_t>& missing, int texels,
                          int iters, const EigenOptions& eigen);

}  // namespace er
