#pragma once
// `etex import colmap DIR [--images IMAGES] --out DATASET`: a COLMAP text model (cameras.txt,
// images.txt) and its images as a dataset whose reference poses are COLMAP's, so a capture made
// elsewhere and solved by COLMAP can be compressed here. Cameras: SIMPLE_PINHOLE, PINHOLE,
// SIMPLE_RADIAL, RADIAL, OPENCV and FULL_OPENCV without k4..k6 (host/export/colmap_model.h); the
// world frame and its unit are COLMAP's.
#include <string>

#include "common/status.h"

namespace er {

struct ColmapImportOptions {
  // The model folder (cameras.txt, images.txt), or a project folder holding sparse/0/ or sparse/.
  std::string dir;
  // The images folder; "" = DIR/images (a project folder's layout), else the model folder.
  std::string images;
  // The dataset folder to create.
  std::string out;

  Status Check() const;
};

// Throws er::Error naming the file (and line) at fault.
void ImportColmap(const ColmapImportOptions& options);

}  // namespace er
