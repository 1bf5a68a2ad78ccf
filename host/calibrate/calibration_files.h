#pragma once
// Where etex calibrate's products go: calibration.json at `path` and its picture next to it
// (`path` without .json + "-residuals.png"), both written atomically.
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace er {

// Returns the picture's path (nothing is written there when `picture` is empty).
std::string WriteCalibrationFiles(const std::string& path, const nlohmann::json& calibration,
                                  const cv::Mat& picture);

}  // namespace er
