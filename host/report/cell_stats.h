#pragma once
// Per-cell figures the report draws: which cell shows Figure 6 best, and how strongly each
// cell's appearance peaks over its poses (a highlight sweeping over it makes its brightest pose
// stand far above its median one), to check that the cells needing the most dimensions are the
// highlights.
#include <cstddef>
#include <vector>

#include "host/synth/synth_model.h"

namespace er {

// Whether model cell c belongs to `light_id` (-1: the model's first light).
bool CellOfLight(const SynthModel& m, std::size_t c, int light_id);

// The cell of `light_id` (-1: first light) with k >= 3 seen at the most poses (ties: the larger
// spread of its first three coefficients); SIZE_MAX when no cell has k >= 3.
std::size_t PickFigure6Cell(const SynthModel& m, int light_id = -1);

// Per model cell: max over its poses of the row's mean luma minus the median over its poses
// (0..255), from the stored eigenspace (R = G V^T + mean).
std::vector<double> LumaPeakOverMedian(const SynthModel& m);

// Model cells with the largest k (of `light_id`), at least one, about `fraction` of them.
std::vector<std::size_t> HighestKCells(const SynthModel& m, double fraction, int light_id = -1);

}  // namespace er
