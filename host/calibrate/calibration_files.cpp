#include "host/calibrate/calibration_files.h"

#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "common/atomic_file.h"
#include "common/status.h"

namespace er {

std::string WriteCalibrationFiles(const std::string& path, const nlohmann::json& calibration,
                                  const cv::Mat& picture) {
  std::string stem = path;
  if (stem.size() > 5 && stem.compare(stem.size() - 5, 5, ".json") == 0) stem.resize(stem.size() - 5);
  const std::string png = stem + "-residuals.png";
  std::vector<std::uint8_t> bytes;
  if (!picture.empty() && !cv::imencode(".png", picture, bytes)) throw Error("cannot encode " + png, Code::kIo);
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) ThrowIfError(MakeDirs(parent.string()));
  if (!bytes.empty()) ThrowIfError(WriteFileAtomic(png, bytes));
  ThrowIfError(WriteFileAtomic(path, calibration.dump(2) + "\n"));
  return png;
}

}  // namespace er
