#pragma once
// The colour frames a cell stage works on: a pose and an image per frame, from a capture folder
// and a poses file (ground truth now, `etex align`'s output later).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/image_io.h"
#include "common/photometry.h"

namespace er {

struct CellFrame {
  std::uint64_t seq = 0;
  std::string file;           // relative to the capture folder
  std::string image_path;     // absolute or relative to the working directory
  int light_id = -1;
  double table_angle_deg = 0;
  Pose3 cam_from_world = Pose3::Identity();
  Intrinsics intrinsics;
  // The capture's calibrated photometry (common/frame_photometry.h), which LoadFrameImage applies.
  std::shared_ptr<const Photometry> photometry;
};

// LoadCellFrames' light filter for "every light's frames" (etex compress without --light on a
// multi-light capture compresses each light on its own, into one model).
constexpr int kAllLights = -2;

// Colour frames of `light_id` (-1: the only light there is; several lights then is an error;
// kAllLights: every light's, in step order) that have a pose, in step order. Throws er::Error when the dataset or poses cannot be read or
// nothing matches.
std::vector<CellFrame> LoadCellFrames(const std::string& dataset_dir, const std::string& poses_path,
                                      int light_id);

// Reads frame f's image (throws er::Error), checking its size against the intrinsics, corrected
// by its photometry.
RgbImage LoadFrameImage(const CellFrame& f);

}  // namespace er
