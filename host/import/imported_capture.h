#pragma once
// What every image import writes: a dataset folder of one colour pass that etex info accepts,
// the views' own calibration as its reference poses (ground_truth/poses.json, the poses the
// stages default to when no alignment has run), and capture.json's $.import describing the source.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/geometry.h"
#include "common/image_io.h"

namespace er {

struct ImportedView {
  std::string source;  // the image's name in the source (the tag's device, messages)
  RgbImage image;
  Pose3 cam_from_world = Pose3::Identity();
  Intrinsics intrinsics;
  double table_angle_deg = 0;
};

struct ImportedCapture {
  std::string format;           // "middlebury", "colmap": the profile is "import-<format>"
  std::string session;          // session id
  std::vector<ImportedView> views;
  nlohmann::json import_info;   // capture.json $.import (its "format" is set from `format`)
  nlohmann::json poses_extra;   // ground_truth/poses.json's other fields (source, note)
};

// Throws er::Error when `out` already holds a capture.
void CheckImportTarget(const std::string& out);

// Writes the folder; throws er::Error.
void WriteImportedCapture(const std::string& out, const ImportedCapture& capture);

}  // namespace er
