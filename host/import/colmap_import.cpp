#include "host/import/colmap_import.h"

#include <algorithm>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/log.h"
#include "common/status.h"
#include "host/export/colmap_model.h"
#include "host/import/camera_ring.h"
#include "host/import/imported_capture.h"
#include "host/import/range_dataset.h"

namespace er {
namespace fs = std::filesystem;
namespace {

std::string ModelFolder(const std::string& dir) {
  std::error_code ec;
  for (const std::string& d : {dir, dir + "/sparse/0", dir + "/sparse"})
    if (fs::exists(d + "/cameras.txt", ec) && fs::exists(d + "/images.txt", ec)) return d;
  throw Error(dir + ": no COLMAP text model (cameras.txt and images.txt here, in sparse/0 or in sparse; "
                    "a binary model converts with colmap model_converter --output_type TXT)",
              Code::kNotFound);
}

std::string ImagesFolder(const ColmapImportOptions& o, const std::string& model) {
  if (!o.images.empty()) return o.images;
  std::error_code ec;
  return fs::is_directory(o.dir + "/images", ec) ? o.dir + "/images" : model;
}

// Any image OpenCV reads (COLMAP projects are often JPEG), as 8-bit RGB.
RgbImage ReadImage(const std::string& path, const std::string& where) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw Error(where + ": image " + path + " is missing or unreadable", Code::kNotFound);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  RgbImage img;
  img.width = rgb.cols;
  img.height = rgb.rows;
  img.data.assign(rgb.data, rgb.data + rgb.total() * 3);
  return img;
}

bool SafeName(const std::string& name) {
  const fs::path p(name);
  if (name.empty() || p.is_absolute()) return false;
  for (const fs::path& part : p)
    if (part == "..") return false;
  return true;
}

}  // namespace

Status ColmapImportOptions::Check() const {
  if (dir.empty()) return {Code::kInvalidArgument, "import colmap: no model folder"};
  if (out.empty()) return {Code::kInvalidArgument, "import colmap: no --out"};
  return Status::Ok();
}

void ImportColmap(const ColmapImportOptions& o) {
  ThrowIfError(o.Check());
  CheckImportTarget(o.out);
  const std::string model_dir = ModelFolder(o.dir);
  const std::string images_dir = ImagesFolder(o, model_dir);
  ColmapModel model = ReadColmapText(model_dir, false);
  if (model.images.empty()) throw Error(model_dir + "/images.txt: no images");
  // Views in name order: a turntable sequence's file names follow the table.
  std::sort(model.images.begin(), model.images.end(),
            [](const ColmapImage& a, const ColmapImage& b) { return a.name < b.name; });

  ImportedCapture capture;
  capture.format = "colmap";
  capture.session = ImportSessionId(capture.format, o.dir);
  std::vector<Vec3> centres;
  nlohmann::json files = nlohmann::json::array();
  for (const ColmapImage& im : model.images) {
    const std::string where = model_dir + "/images.txt, image " + std::to_string(im.id);
    if (!SafeName(im.name)) throw Error(where + ": image name \"" + im.name + "\" leaves the images folder");
    const ColmapCamera& cam = *model.Camera(im.camera_id);
    ImportedView v;
    v.source = im.name;
    v.image = ReadImage(images_dir + "/" + im.name, where);
    if (v.image.width != cam.width || v.image.height != cam.height)
      throw Error(where + ": " + im.name + " is " + std::to_string(v.image.width) + "x" +
                  std::to_string(v.image.height) + ", its camera " + std::to_string(cam.id) + " " +
                  std::to_string(cam.width) + "x" + std::to_string(cam.height));
    v.intrinsics = ColmapIntrinsics(cam);
    v.cam_from_world = im.cam_from_world;
    centres.push_back(im.cam_from_world.inverse().translation());
    files.push_back({{"seq", capture.views.size() + 1}, {"source", im.name}, {"image_id", im.id},
                     {"camera_id", im.camera_id}, {"camera_model", cam.model}});
    capture.views.push_back(std::move(v));
  }
  const RingAngles ring = TableAnglesFromRing(centres);
  for (std::size_t i = 0; i < capture.views.size(); ++i) capture.views[i].table_angle_deg = ring.angle_deg[i];

  const auto vec = [](const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  capture.poses_extra = {{"source", "colmap " + model_dir},
                         {"note", "COLMAP's poses; world = the COLMAP model's frame and unit; "
                                  "table_angle_deg = camera azimuth about the fitted ring axis"}};
  capture.import_info = {{"source", fs::absolute(model_dir).lexically_normal().string()},
                         {"images", fs::absolute(images_dir).lexically_normal().string()},
                         {"files", files},
                         {"ring", {{"centre_world", vec(ring.ring.centre)}, {"axis_world", vec(ring.ring.axis)}}}};
  WriteImportedCapture(o.out, capture);
  Log("import")->info("colmap: {} views, {} cameras from {} into {}", capture.views.size(), model.cameras.size(),
                      model_dir, o.out);
}

}  // namespace er
