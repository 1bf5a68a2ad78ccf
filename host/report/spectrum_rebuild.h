#pragma once
// Figure 4's spectrum for a model whose metrics lack it: the cells are cut again from the
// capture's frames with the model's own options (cell size, chroma, visibility, imputation,
// mean, T) and decomposed keeping every eigenvalue. The same cells etex compress saw, so the same
// spectra; the cost is that of etex compress's cell stage.
#include <vector>

#include <nlohmann/json.hpp>

#include "host/cells/cell_frames.h"
#include "host/synth/synth_model.h"

namespace er {

// `frames`: the model's poses of one light with image_path set.
nlohmann::json RebuildSpectrum(const SynthModel& m, const std::vector<CellFrame>& frames, int max_dims,
                               int threads);

}  // namespace er
