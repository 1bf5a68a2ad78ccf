#include "host/calibrate/calibrate_images.h"

#include <algorithm>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "host/calibrate/calibration_files.h"
#include "common/geometry.h"
#include "host/calibrate/residual_picture.h"

namespace er {

std::vector<std::string> ListImages(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" || ext == ".bmp")
      files.push_back(e.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

ImagesCalibration CalibrateFromImages(const std::string& dir, const BoardSpec& b, const IntrinsicsOptions& o) {
  if (!std::filesystem::is_directory(dir)) throw Error(dir + ": no such folder");
  ImagesCalibration c;
  c.board = b;
  const std::vector<std::string> files = ListImages(dir);
  c.images = static_cast<int>(files.size());
  if (files.empty()) throw Error(dir + ": no images (png, jpg, tif, bmp) in the folder");
  std::vector<CalibrationView> views;
  std::vector<cv::Mat> used;
  int width = 0, height = 0;
  for (const std::string& f : files) {
    const cv::Mat grey = cv::imread(dir + "/" + f, cv::IMREAD_GRAYSCALE);
    if (grey.empty()) {
      c.left_out.push_back({f, "not a readable image"});
      continue;
    }
    if (width == 0) {
      width = grey.cols;
      height = grey.rows;
    } else if (grey.cols != width || grey.rows != height) {
      c.left_out.push_back({f, std::to_string(grey.cols) + " x " + std::to_string(grey.rows) + ", not the " +
                                   std::to_string(width) + " x " + std::to_string(height) + " of the first image"});
      continue;
    }
    CalibrationView v{f, DetectBoard(grey, b, o.min_corners)};
    if (!v.detection.usable()) {
      c.left_out.push_back({f, v.detection.problem});
      continue;
    }
    spdlog::debug("calibrate: {}: {} corners", f, v.detection.ids.size());
    views.push_back(std::move(v));
    used.push_back(grey);
  }
  try {
    c.intrinsics = CalibrateIntrinsics(views, b, width, height, o);
  } catch (const Error& e) {
    std::string msg = e.what();
    for (const LeftOutImage& l : c.left_out) msg += "\n  left out " + l.image + ": " + l.reason;
    throw Error(msg, e.code());
  }
  c.picture = ResidualPicture(used, views, c.intrinsics);
  return c;
}

nlohmann::json ImagesCalibration::ToJson() const {
  nlohmann::json left = nlohmann::json::array();
  for (const LeftOutImage& l : left_out) left.push_back({{"image", l.image}, {"reason", l.reason}});
  return {{"camera", {{"intrinsics", IntrinsicsToJson(intrinsics.camera)}}},
          {"residuals", intrinsics.ToJson()},
          {"provenance", {{"method", "images"}, {"board", BoardSpecToJson(board)}, {"images", images},
                          {"left_out", left}}}};
}

std::string WriteImagesCalibration(const std::string& path, const ImagesCalibration& c) {
  return WriteCalibrationFiles(path, c.ToJson(), c.picture);
}

}  // namespace er
