#pragma once
// `etex report`: one HTML page (DIR/index.html) with the capture's Table 1 row beside the
// paper's, Figure 4 (eigen ratio and error against dimensions), Figure 6 (one cell's G in its
// first three dimensions, captured and interpolated poses), input vs synthesised frames with
// error maps, and the histogram of k with the highest-k cells shown on the object.
#include <string>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace er {

struct ReportOptions {
  // The capture folder (its colour images are the "input" frames).
  std::string dataset;
  // The model (etex compress --out); its metrics MODEL.json must sit beside it. "" =
  // DATASET/etex/model.etex.
  std::string model;
  // Output folder; "" = DATASET/etex/report.
  std::string out;
  // The mesh; "" = the path recorded in the model.
  std::string mesh;
  // Input / synthesised / error triples shown (evenly spaced captured poses).
  int frames = 4;
  // When MODEL.json has no "spectrum", rebuild the cells with the model's options to get it
  // (costs about the cell stage of etex compress); false: the page says it is missing.
  bool recompute_spectrum = true;
  // Figure 4's dimensions axis.
  int max_dims = 30;
  // Spacing of Figure 6's interpolated poses (degrees).
  double interp_step_deg = 3.0;
  // Fraction of cells (largest k) shown on the object.
  double top_fraction = 0.05;
  // Full scale of the error maps (0..255 units of mean |error| over RGB).
  double error_full_scale = 24.0;
  // Real pixels brighter than this (largest channel) count as object.
  int background_level = 12;
  // Worker threads; 0 = hardware concurrency.
  int threads = 0;

  Status Check() const;
  // DATASET/etex/model.etex and DATASET/etex/report where the fields are empty.
  ReportOptions Resolved() const;
};

// Writes the page and its pictures; returns a summary (the Table 1 row, the files, notes).
// Throws er::Error: kNotFound for a missing model or MODEL.json, kInvalidArgument for bad options.
nlohmann::json RunReport(const ReportOptions& options);

}  // namespace er
