#include "common/frame_photometry.h"

#include <array>
#include <filesystem>

#include "common/json_reader.h"
#include "common/srgb.h"

namespace er {

namespace {

Status CalibrationPhotometry(const nlohmann::json& calibration, const std::string& dir, Photometry& out) {
  out = Photometry();
  const nlohmann::json& cal = calibration.contains("calibration") ? calibration["calibration"] : calibration;
  if (!cal.is_object() || !cal.contains("photometry")) return Status::Ok();
  return PhotometryFromJson(cal["photometry"], out, dir + "/" + kCalibrationFile + ": $.photometry");
}

}  // namespace

Status DatasetPhotometry(const Dataset& d, Photometry& out) { return CalibrationPhotometry(d.calibration, d.dir, out); }

Status FolderPhotometry(const std::string& dir, Photometry& out) {
  out = Photometry();
  const std::string path = dir + "/" + kCalibrationFile;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::Ok();
  nlohmann::json calibration;
  ER_RETURN_IF_ERROR(ReadJsonFile(path, calibration));
  return CalibrationPhotometry(calibration, dir, out);
}

Status CorrectFrame(const Photometry& p, RgbImage& img) {
  if (p.IsIdentity()) return Status::Ok();
  if (p.width > 0 && (p.width != img.width || p.height != img.height))
    return {Code::kInvalidArgument, "photometry: the vignetting was measured on " + std::to_string(p.width) + "x" +
                                        std::to_string(p.height) + " frames, this one is " +
                                        std::to_string(img.width) + "x" + std::to_string(img.height)};
  std::array<std::array<float, 256>, 3> linear{};
  for (int c = 0; c < 3; ++c)
    for (int v = 0; v < 256; ++v)
      linear[c][v] = static_cast<float>(p.InverseResponse(v) / p.white_balance[c]);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float flat = static_cast<float>(1.0 / p.Vignetting(x + 0.5, y + 0.5));
      std::uint8_t* px = img.At(x, y);
      for (int c = 0; c < 3; ++c)
        px[c] = static_cast<std::uint8_t>(std::lround(LinearToSrgb255(linear[c][px[c]] * flat)));
    }
  return Status::Ok();
}

}  // namespace er
