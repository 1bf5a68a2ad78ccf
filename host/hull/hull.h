#pragma once
// `etex hull`: a visual hull from calibrated colour frames. Silhouettes by threshold and
// morphology (or against a backdrop capture), a box from the frusta and a coarse carve, a fine carve as a signed distance,
// marching cubes, smoothing and decimation; scored by how the hull's projection matches each
// view's silhouette.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/mesh.h"
#include "host/hull/backdrop_silhouette.h"
#include "host/hull/carve.h"
#include "host/hull/hull_surface.h"
#include "host/hull/silhouette.h"

namespace er {

struct HullOptions {
  std::string poses;              // poses file; empty: DefaultPosesPath(dataset)
  SilhouetteOptions silhouette;   // threshold and morphology
  // A calibration capture with a backdrop pass: silhouettes against the empty table
  // (backdrop_silhouette.h) in place of the threshold. Empty: the threshold.
  std::string backdrop;
  BackdropOptions backdrop_options;
  // 256: a voxel of the dino's box is then about 2 px in its images (128: 5 px, and the outline's
  // error with it); 10 s and 0.68 GB peak on this machine (128: 2.4 s, 0.22 GB).
  int voxels = 256;               // grid voxels per side of the (cubic) fine grid
  double margin_voxels = 2;       // empty voxels kept around the coarse hull's box
  double truncation_voxels = 3;   // distances clamped to this many voxels
  int coarse_cells = 48;          // coarse carve resolution (cells along the longest side)
  HullSurfaceOptions surface;     // smoothing and decimation
  bool all_views = false;         // carve with every view, even ones the data set marks bad

  Status Check() const;
};

struct HullViewScore {
  std::uint64_t seq = 0;
  std::string file;
  bool carved = true;   // used for carving (its silhouette counts as good)
  double iou = 0;       // hull's projected silhouette vs the view's silhouette
};

struct HullResult {
  TriMesh mesh;
  std::string poses_path;
  AlignedBox box;               // the coarse hull's box the grid is built around
  int grid = 0;                 // voxels per side
  double voxel = 0;             // metres
  std::size_t voxels_inside = 0;
  std::vector<HullViewScore> views;
  double mean_iou = 0, min_iou = 0;          // over carved views
  double mean_iou_all = 0, min_iou_all = 0;  // over every view
  // With a ground-truth mesh (simulated capture): fraction of its vertices inside the hull or
  // within one voxel of it, and strictly inside; -1 without one.
  double truth_within_voxel = -1, truth_inside = -1;
  double seconds = 0;
  nlohmann::json timings;       // seconds per step

  nlohmann::json ToJson() const;
};

// Throws er::Error on bad options or input.
HullResult BuildHull(const std::string& dataset, const HullOptions& o);

}  // namespace er
