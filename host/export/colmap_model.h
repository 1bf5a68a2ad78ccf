#pragma once
// COLMAP's sparse model as text (cameras.txt, images.txt, points3D.txt), the reader and writer
// `etex export --format colmap` and `etex import colmap` share.
//
// Conventions, COLMAP's and ours alike: images.txt holds cam_from_world (quaternion QW QX QY QZ
// and translation), the camera looks down +z with x right and y down; the image's top-left corner
// is (0, 0) and pixel (i, j)'s centre is at (i + 0.5, j + 0.5). So fx, fy, cx, cy, k1, k2, p1, p2
// pass through unchanged.
//
// Camera models: one row each in kColmapCameraModels; nothing else branches on the model.
#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.h"

namespace er {

struct ColmapCameraModel {
  const char* name;   // as cameras.txt spells it
  int params;         // number of PARAMS[] values
  const char* order;  // their names, for messages and the doc
  // The params from an Intrinsics; false when the model cannot hold its distortion.
  bool (*from_intrinsics)(const Intrinsics& k, std::vector<double>& params);
  // Intrinsics (width, height already set) from the params; false when the params use terms our
  // model lacks (FULL_OPENCV's k4..k6).
  bool (*to_intrinsics)(const std::vector<double>& params, Intrinsics& k);
};

// SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV.
const std::vector<ColmapCameraModel>& ColmapCameraModels();
// The row named `name`; nullptr when COLMAP has it but we do not read it (fisheye models), or
// it is no COLMAP model.
const ColmapCameraModel* FindColmapCameraModel(const std::string& name);
// The model an export writes for `k`: OPENCV, or FULL_OPENCV when k3 != 0 (OPENCV has no k3).
const ColmapCameraModel& ColmapModelFor(const Intrinsics& k);

struct ColmapCamera {
  std::uint32_t id = 0;
  std::string model;  // a ColmapCameraModel name
  int width = 0;
  int height = 0;
  std::vector<double> params;
};

struct ColmapImage {
  std::uint32_t id = 0;
  Pose3 cam_from_world = Pose3::Identity();
  std::uint32_t camera_id = 0;
  std::string name;  // path relative to the images folder
};

struct ColmapPoint {
  std::uint64_t id = 0;
  Vec3 xyz = Vec3::Zero();
  std::uint8_t rgb[3] = {0, 0, 0};
  double error = 0;  // mean reprojection error; no track here: the points come from the mesh
};

struct ColmapModel {
  std::vector<ColmapCamera> cameras;
  std::vector<ColmapImage> images;
  std::vector<ColmapPoint> points;

  const ColmapCamera* Camera(std::uint32_t id) const;
};

// The camera's Intrinsics; throws er::Error (kUnsupported) for a model we do not read.
Intrinsics ColmapIntrinsics(const ColmapCamera& camera);

// Writes DIR/cameras.txt, images.txt, points3D.txt (numbers to 17 significant digits, so a pose
// reads back to the last bit). DIR must exist. Throws er::Error.
void WriteColmapText(const std::string& dir, const ColmapModel& model);
// Reads DIR/cameras.txt and images.txt (points3D.txt when present); errors name the file and
// line. Every image's camera must be listed. Throws er::Error.
ColmapModel ReadColmapText(const std::string& dir, bool read_points = true);

}  // namespace er
