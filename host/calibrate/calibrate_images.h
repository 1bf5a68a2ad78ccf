#pragma once
// etex calibrate --images: the camera's intrinsics from a folder of board photos. Every image is
// read and searched for the board; those that cannot be used are left out, each with its
// reason; the rest go to CalibrateIntrinsics.
//
// calibration.json written in this mode holds only what photos determine:
//   {"camera": {"intrinsics": {...}},          IntrinsicsToJson: size, fx fy cx cy, distortion
//    "residuals": {...},                       IntrinsicsResult::ToJson
//    "provenance": {"method": "images", "board": {...}, "images": N, "left_out": [{image, reason}]}}
// camera.cam_from_table is absent: the camera's pose on the rig needs the rig sweep.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/board_spec.h"
#include "host/calibrate/intrinsics_calibration.h"

namespace er {

struct LeftOutImage {
  std::string image;   // file name
  std::string reason;
};

struct ImagesCalibration {
  BoardSpec board;
  int images = 0;                      // image files in the folder
  std::vector<LeftOutImage> left_out;
  IntrinsicsResult intrinsics;
  cv::Mat picture;                     // ResidualPicture of the used views
  nlohmann::json ToJson() const;       // calibration.json
};

// Image files of `dir` (png, jpg, jpeg, tif, tiff, bmp), sorted by name.
std::vector<std::string> ListImages(const std::string& dir);

// Throws er::Error: kInvalidArgument for a folder without images, another code when the usable
// views cannot determine the intrinsics (the message names what is missing and which images
// were left out).
ImagesCalibration CalibrateFromImages(const std::string& dir, const BoardSpec& b, const IntrinsicsOptions& o);

// calibration.json at `path` and the picture next to it (`path` without .json + "-residuals.png"),
// both atomically. Returns the picture's path.
std::string WriteImagesCalibration(const std::string& path, const ImagesCalibration& c);

}  // namespace er
