#include "host/import/middlebury.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/image_io.h"
#include "common/log.h"
#include "common/status.h"
#include "host/import/camera_ring.h"
#include "host/import/imported_capture.h"
#include "host/import/range_dataset.h"

namespace er {
namespace fs = std::filesystem;
namespace {

struct ParCamera {
  std::string name;  // image file name, relative to the folder
  int line = 0;      // in the par file, for messages
  Mat3 k;
  Mat3 r;
  Vec3 t;
};

std::vector<std::string> SplitWords(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

bool ParseDouble(const std::string& s, double& out) {
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(out);
}

// The one file in `dir` whose name ends with `suffix`; empty when there is none.
std::string FindBySuffix(const std::string& dir, const std::string& suffix, bool required) {
  std::vector<std::string> hits;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      hits.push_back(e.path().string());
  }
  if (ec) throw Error(dir + ": cannot list the folder (" + ec.message() + ")", Code::kNotFound);
  std::sort(hits.begin(), hits.end());
  if (hits.size() > 1)
    throw Error(dir + ": more than one *" + suffix + " file (" + hits[0] + ", " + hits[1] +
                "); import one data set at a time");
  if (hits.empty() && required) throw Error(dir + ": no *" + suffix + " camera file", Code::kNotFound);
  return hits.empty() ? std::string() : hits[0];
}

void CheckCamera(const std::string& where, const ParCamera& c) {
  const Mat3& k = c.k;
  if (std::abs(k(1, 0)) > 1e-9 || std::abs(k(2, 0)) > 1e-9 || std::abs(k(2, 1)) > 1e-9 ||
      std::abs(k(2, 2) - 1.0) > 1e-9)
    throw Error(where + ": K is not upper triangular with k33 = 1");
  if (k(0, 0) <= 0 || k(1, 1) <= 0) throw Error(where + ": K has a focal length <= 0");
  if (std::abs(k(0, 1)) > 1e-6 * k(0, 0))
    throw Error(where + ": K has skew " + std::to_string(k(0, 1)) + " (pinhole without skew only)",
                Code::kUnsupported);
  if ((c.r.transpose() * c.r - Mat3::Identity()).norm() > 1e-4 || c.r.determinant() < 0)
    throw Error(where + ": R is not a rotation (R^T R differs from I, or det < 0)");
}

std::vector<ParCamera> ReadPar(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open", Code::kNotFound);
  std::vector<ParCamera> cams;
  long declared = -1;
  int declared_line = 0;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::vector<std::string> w = SplitWords(line);
    const std::string where = path + " line " + std::to_string(n);
    if (w.empty()) continue;
    if (declared < 0 && cams.empty() && w.size() == 1) {
      char* end = nullptr;
      declared = std::strtol(w[0].c_str(), &end, 10);
      if (*end != '\0' || declared <= 0)
        throw Error(where + ": expected the number of images, got \"" + w[0] + "\"");
      declared_line = n;
      continue;
    }
    if (w.size() != 22)
      throw Error(where + ": expected 22 fields (imgname k11..k33 r11..r33 t1 t2 t3), got " +
                  std::to_string(w.size()));
    ParCamera c;
    c.name = w[0];
    c.line = n;
    double v[21];
    for (int i = 0; i < 21; ++i)
      if (!ParseDouble(w[i + 1], v[i]))
        throw Error(where + ": field " + std::to_string(i + 2) + " is not a number: \"" + w[i + 1] + "\"");
    for (int i = 0; i < 9; ++i) c.k(i / 3, i % 3) = v[i];
    for (int i = 0; i < 9; ++i) c.r(i / 3, i % 3) = v[9 + i];
    c.t = Vec3(v[18], v[19], v[20]);
    CheckCamera(where, c);
    if (c.name.find('/') != std::string::npos || c.name == "." || c.name == "..")
      throw Error(where + ": image name \"" + c.name + "\" must be a file in the folder");
    for (const ParCamera& o : cams)
      if (o.name == c.name)
        throw Error(where + ": image " + c.name + " listed twice (also line " + std::to_string(o.line) + ")");
    cams.push_back(std::move(c));
  }
  if (cams.empty()) throw Error(path + ": no cameras");
  if (declared >= 0 && declared != static_cast<long>(cams.size()))
    throw Error(path + " line " + std::to_string(declared_line) + ": says " + std::to_string(declared) +
                " images, the file lists " + std::to_string(cams.size()));
  return cams;
}

std::vector<std::string> ReadGoodList(const std::string& path, const std::vector<ParCamera>& cams) {
  std::vector<std::string> good;
  if (path.empty()) return good;
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open", Code::kNotFound);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::vector<std::string> w = SplitWords(line);
    if (w.empty()) continue;
    if (w.size() != 1)
      throw Error(path + " line " + std::to_string(n) + ": expected one image name, got " +
                  std::to_string(w.size()) + " fields");
    if (std::none_of(cams.begin(), cams.end(), [&](const ParCamera& c) { return c.name == w[0]; }))
      throw Error(path + " line " + std::to_string(n) + ": " + w[0] + " is not in the camera file");
    good.push_back(w[0]);
  }
  return good;
}

}  // namespace

void ImportMiddlebury(const std::string& dir, const std::string& out) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir + ": no such folder", Code::kNotFound);
  CheckImportTarget(out);
  const std::string par_path = FindBySuffix(dir, "_par.txt", true);
  const std::vector<ParCamera> cams = ReadPar(par_path);
  const std::vector<std::string> good =
      ReadGoodList(FindBySuffix(dir, "_good_silhouette_images.txt", false), cams);

  // Every image is read (and checked against its K) before anything is written.
  std::vector<RgbImage> images(cams.size());
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const ParCamera& c = cams[i];
    const std::string where = par_path + " line " + std::to_string(c.line);
    const std::string img_path = (fs::path(dir) / c.name).string();
    if (!fs::exists(img_path, ec)) throw Error(where + ": image " + img_path + " is missing", Code::kNotFound);
    if (Status s = ReadPng(img_path, images[i]); !s.ok())
      throw Error(where + ": image " + img_path + " is unreadable (" + s.message() + ")", Code::kDataLoss);
    const RgbImage& img = images[i];
    const double cx = c.k(0, 2), cy = c.k(1, 2);
    // A principal point far from the image centre means the K was made for another image size.
    if (cx < 0.1 * img.width || cx > 0.9 * img.width || cy < 0.1 * img.height || cy > 0.9 * img.height)
      throw Error(where + ": principal point (" + std::to_string(cx) + ", " + std::to_string(cy) +
                  ") does not fit the " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                  " image " + img_path);
  }

  ImportedCapture capture;
  capture.format = "middlebury";
  capture.session = ImportSessionId(capture.format, dir);
  std::vector<Vec3> centres;
  for (const ParCamera& c : cams) centres.push_back(-c.r.transpose() * c.t);
  const RingAngles ring = TableAnglesFromRing(centres);
  nlohmann::json files = nlohmann::json::array();
  for (std::size_t i = 0; i < cams.size(); ++i) {
    ImportedView v;
    v.source = cams[i].name;
    v.image = std::move(images[i]);
    v.cam_from_world.linear() = cams[i].r;
    v.cam_from_world.translation() = cams[i].t;
    v.table_angle_deg = ring.angle_deg[i];
    const Mat3& k = cams[i].k;
    v.intrinsics.width = v.image.width;
    v.intrinsics.height = v.image.height;
    v.intrinsics.fx = k(0, 0);
    v.intrinsics.fy = k(1, 1);
    // Middlebury's K puts the first pixel's centre at (0, 0); ours puts it at (0.5, 0.5).
    v.intrinsics.cx = k(0, 2) + 0.5;
    v.intrinsics.cy = k(1, 2) + 0.5;
    capture.views.push_back(std::move(v));
    const bool is_good = std::find(good.begin(), good.end(), cams[i].name) != good.end();
    files.push_back({{"seq", i + 1}, {"source", cams[i].name}, {"good_silhouette", is_good}});
  }
  const auto vec = [](const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  capture.poses_extra = {{"source", "middlebury " + par_path},
                         {"note", "the data set's own calibration; world = the Middlebury frame; "
                                  "table_angle_deg = camera azimuth about the fitted ring axis"}};
  capture.import_info = {{"source", fs::absolute(dir).lexically_normal().string()},
                         {"par_file", fs::path(par_path).filename().string()},
                         {"files", files},
                         {"has_good_silhouette_list", !good.empty()},
                         // The dark cloth behind the object lies below this, the object above
                         // (the authors' silhouette threshold; etex align's silhouette term reads it).
                         {"object_level", kMiddleburyObjectLevel},
                         {"ring", {{"centre_world", vec(ring.ring.centre)}, {"axis_world", vec(ring.ring.axis)}}}};
  WriteImportedCapture(out, capture);
  const double step = cams.size() > 1 ? ring.angle_deg[1] - ring.angle_deg[0] : 0.0;
  Log("import")->info("middlebury: {} views from {} into {} (ring step {:.2f} deg)", cams.size(), par_path, out, step);
}

}  // namespace er
