#include "host/import/middlebury.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/crc32c.h"
#include "common/dataset.h"
#include "common/frame_tag.h"
#include "common/image_io.h"
#include "common/log.h"
#include "common/poses.h"
#include "common/status.h"

namespace er {
namespace fs = std::filesystem;
namespace {

constexpr double kPi = 3.14159265358979323846;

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

// The ring the cameras lie on: its axis (normal of the best plane through the camera centres)
// and centre. The axis sign is chosen so the table angles grow with the file order.
struct Ring {
  Vec3 centre;
  Vec3 axis;
  Vec3 x;  // towards the first camera
};

Ring FitRing(const std::vector<Vec3>& centres) {
  Ring ring;
  ring.centre = Vec3::Zero();
  for (const Vec3& c : centres) ring.centre += c;
  ring.centre /= static_cast<double>(centres.size());
  Mat3 cov = Mat3::Zero();
  for (const Vec3& c : centres) cov += (c - ring.centre) * (c - ring.centre).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
  ring.axis = eig.eigenvectors().col(0);  // smallest spread: the plane's normal
  const Vec3 d0 = centres[0] - ring.centre;
  ring.x = (d0 - d0.dot(ring.axis) * ring.axis).normalized();
  return ring;
}

// Azimuth of a camera centre about the ring's axis, degrees, counter-clockwise about the axis.
double Azimuth(const Ring& ring, const Vec3& c) {
  const Vec3 y = ring.axis.cross(ring.x);
  const Vec3 d = c - ring.centre;
  return std::atan2(d.dot(y), d.dot(ring.x)) * 180.0 / kPi;
}

double Wrap360(double a) {
  a = std::fmod(a, 360.0);
  return a < 0 ? a + 360.0 : a;
}

std::string SessionIdFor(const std::string& dir) {
  std::string name = fs::path(dir).lexically_normal().filename().string();
  if (name.empty()) name = fs::path(dir).lexically_normal().parent_path().filename().string();
  std::string id = "middlebury-";
  for (char c : name) id += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return id;
}

}  // namespace

void ImportMiddlebury(const std::string& dir, const std::string& out) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir + ": no such folder", Code::kNotFound);
  if (fs::exists(fs::path(out) / kCaptureFile, ec) || fs::exists(fs::path(out) / kTagsFile, ec))
    throw Error(out + ": already holds a capture; import into a new folder");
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

  std::vector<Pose3> cam_from_world(cams.size());
  std::vector<Vec3> centres;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    Pose3 p = Pose3::Identity();
    p.linear() = cams[i].r;
    p.translation() = cams[i].t;
    cam_from_world[i] = p;
    centres.push_back(-cams[i].r.transpose() * cams[i].t);
  }
  // The frames carry no table angle: the rig's convention turns the object by +a, which moves
  // the camera by -a about the axis, so a = -(azimuth - first azimuth).
  Ring ring = FitRing(centres);
  std::vector<double> angle(cams.size(), 0.0);
  if (cams.size() >= 3) {
    auto angles_for = [&](const Ring& r) {
      std::vector<double> a(cams.size());
      const double a0 = Azimuth(r, centres[0]);
      for (std::size_t i = 0; i < cams.size(); ++i) a[i] = Wrap360(a0 - Azimuth(r, centres[i])) + 0.0;
      return a;
    };
    angle = angles_for(ring);
    if (angle[1] > 180.0) {
      ring.axis = -ring.axis;
      angle = angles_for(ring);
    }
  }

  const std::string session = SessionIdFor(dir);
  ThrowIfError(MakeDirs(out + "/colour"));
  ThrowIfError(MakeDirs(out + "/ground_truth"));
  std::string tags;
  PosesFile poses;
  nlohmann::json files = nlohmann::json::array();
  for (std::size_t i = 0; i < cams.size(); ++i) {
    FrameTag t;
    t.session_id = session;
    t.seq = i + 1;
    t.pass = Pass::kColour;
    t.light_id = 0;
    t.step_index = static_cast<int>(i);
    t.commanded_angle_deg = angle[i];
    t.measured_angle_deg = angle[i];
    t.device = "middlebury:" + cams[i].name;
    t.pixel_format = "RGB24";
    t.width = images[i].width;
    t.height = images[i].height;
    t.payload_crc32c = Crc32c(0, images[i].data.data(), images[i].data.size());
    ThrowIfError(WritePng(out + "/" + FrameFileName(t), images[i]));
    tags += t.ToJson().dump() + "\n";

    FramePose f;
    f.seq = t.seq;
    f.file = FrameFileName(t);
    f.light_id = 0;
    f.table_angle_deg = angle[i];
    f.cam_from_world = cam_from_world[i];
    const Mat3& k = cams[i].k;
    f.intrinsics.width = images[i].width;
    f.intrinsics.height = images[i].height;
    f.intrinsics.fx = k(0, 0);
    f.intrinsics.fy = k(1, 1);
    // Middlebury's K puts the first pixel's centre at (0, 0); ours puts it at (0.5, 0.5).
    f.intrinsics.cx = k(0, 2) + 0.5;
    f.intrinsics.cy = k(1, 2) + 0.5;
    poses.frames.push_back(f);
    const bool is_good = std::find(good.begin(), good.end(), cams[i].name) != good.end();
    files.push_back({{"seq", t.seq}, {"source", cams[i].name}, {"good_silhouette", is_good}});
  }
  const auto vec = [](const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  poses.extra = {{"source", "middlebury " + par_path},
                 {"note", "the data set's own calibration; world = the Middlebury frame; "
                          "table_angle_deg = camera azimuth about the fitted ring axis"}};
  ThrowIfError(WritePoses(out + "/ground_truth/poses.json", poses));

  const std::uint64_t n = cams.size();
  const double step = n > 1 ? angle[1] - angle[0] : 0.0;
  nlohmann::json import_info = {{"format", "middlebury"},
                                {"source", fs::absolute(dir).lexically_normal().string()},
                                {"par_file", fs::path(par_path).filename().string()},
                                {"files", files},
                                {"has_good_silhouette_list", !good.empty()},
                                // The dark cloth behind the object lies below this, the object above
                                // (the authors' silhouette threshold; etex align's silhouette term reads it).
                                {"object_level", kMiddleburyObjectLevel},
                                {"ring", {{"centre_world", vec(ring.centre)}, {"axis_world", vec(ring.axis)}}}};
  nlohmann::json capture = {
      {"session_id", session},
      {"profile", "import-middlebury"},
      {"rig_name", "middlebury"},
      {"started_unix_ms", 0},
      {"passes", {{{"pass", "colour"}, {"count", n}, {"lights", {0}}, {"start_deg", 0.0}, {"step_deg", step}}}},
      {"status", "complete"},
      {"start_seq", 0},
      {"attachments", nlohmann::json::array()},
      {"end", {{"seq", n + 1}, {"status", "complete"}, {"reason", ""}, {"messages", n + 2},
               {"frames", {{"colour", n}, {"range", 0}, {"calibration", 0}}}}},
      {"received", {{"colour", n}, {"range", 0}, {"calibration", 0}}},
      {"import", import_info}};
  // No rig ran this capture: the rig-config says so, the calibration holds only the camera.
  nlohmann::json rig = {{"name", "middlebury"}, {"imported", true}};
  nlohmann::json calib = {{"camera", {{"intrinsics", IntrinsicsToJson(poses.frames[0].intrinsics)}}},
                          {"note", "per-frame cameras are in ground_truth/poses.json"}};
  ThrowIfError(WriteFileAtomic(out + "/" + kRigConfigFile, rig.dump(1) + "\n"));
  ThrowIfError(WriteFileAtomic(out + "/" + kCalibrationFile, calib.dump(1) + "\n"));
  ThrowIfError(WriteFileAtomic(out + "/" + kTagsFile, tags));
  ThrowIfError(WriteFileAtomic(out + "/" + kCaptureFile, capture.dump(1) + "\n"));
  Log("import")->info("middlebury: {} views from {} into {} (ring step {:.2f} deg)", n, par_path, out, step);
}

}  // namespace er
