#pragma once
// Cell matrices on disk for the NumPy reference (scripts/reference/eigen_reference.py) and for
// re-running a benchmark on the same cells: one .npy file per cell plus index.json.
//   index.json: {"format": "etex-cells-1", "cells": [{"id", "file", "M", "D", "texels", "poses"}]}
// NPY is written here because the v1.0 format is a 10-byte preamble and a Python-dict header
// (numpy.org/neps/nep-0001-npy-format); no Debian C++ library packages it.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/eigen/compress_cells.h"

namespace er {

// float32, C order (row m = pose m), NPY v1.0. Throws er::Error on I/O failure.
void WriteNpy(const std::string& path, const Eigen::MatrixXf& X);
// Reads a 2-D '<f4' array (either order). Throws er::Error naming the file on anything else.
Eigen::MatrixXf ReadNpy(const std::string& path);

// Writes every cell and the index into dir (created if missing).
void ExportCells(const std::string& dir, const std::vector<CellInput>& cells);
std::vector<CellInput> ImportCells(const std::string& dir);

}  // namespace er
