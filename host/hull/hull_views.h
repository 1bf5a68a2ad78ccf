#pragma once
// The calibrated views a hull is carved from: each colour frame's pose, intrinsics and
// silhouette, read from a dataset and a poses file.
#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "host/hull/backdrop_silhouette.h"
#include "host/hull/silhouette.h"

namespace er {

struct HullView {
  std::uint64_t seq = 0;
  std::string file;              // relative to the dataset
  Intrinsics intrinsics;
  Pose3 cam_from_world = Pose3::Identity();
  Mask silhouette;
  bool carve = true;             // false: the data set marks its silhouette as bad; scored only
};

// The poses file a hull uses when none is given: the aligned poses (DATASET/etex/poses.json)
// when present, else the ground truth (a simulated rig's, or an import's given calibration).
std::string DefaultPosesPath(const std::string& dataset);

// Views of every frame in the poses file whose image is in the dataset. A data set imported
// with a list of good silhouettes (capture.json's import.files[].good_silhouette) marks the
// others carve = false unless `all_views`. With `backdrop`, each silhouette is the frame (through
// the dataset's photometry) against the backdrop of its light at its tagged table angle; else the
// threshold `sil`. Throws er::Error naming the file on bad input.
std::vector<HullView> LoadHullViews(const std::string& dataset, const std::string& poses_path,
                                    const SilhouetteOptions& sil, bool all_views,
                                    const BackdropFrames* backdrop = nullptr, const BackdropOptions& bo = {});

}  // namespace er
