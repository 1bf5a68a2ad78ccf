#include "host/export/colmap_model.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <Eigen/SVD>

#include "common/atomic_file.h"
#include "common/status.h"

namespace er {
namespace {

bool NoDistortion(const Intrinsics& k) { return !k.HasDistortion(); }
bool OnlyRadial(const Intrinsics& k) { return k.p1 == 0 && k.p2 == 0 && k.k3 == 0; }

const std::vector<ColmapCameraModel> kModels = {
    {"SIMPLE_PINHOLE", 3, "f, cx, cy",
     [](const Intrinsics& k, std::vector<double>& p) {
       p = {k.fx, k.cx, k.cy};
       return k.fx == k.fy && NoDistortion(k);
     },
     [](const std::vector<double>& p, Intrinsics& k) {
       k.fx = k.fy = p[0], k.cx = p[1], k.cy = p[2];
       return true;
     }},
    {"PINHOLE", 4, "fx, fy, cx, cy",
     [](const Intrinsics& k, std::vector<double>& p) {
       p = {k.fx, k.fy, k.cx, k.cy};
       return NoDistortion(k);
     },
     [](const std::vector<double>& p, Intrinsics& k) {
       k.fx = p[0], k.fy = p[1], k.cx = p[2], k.cy = p[3];
       return true;
     }},
    {"SIMPLE_RADIAL", 4, "f, cx, cy, k",
     [](const Intrinsics& k, std::vector<double>& p) {
       p = {k.fx, k.cx, k.cy, k.k1};
       return k.fx == k.fy && OnlyRadial(k) && k.k2 == 0;
     },
     [](const std::vector<double>& p, Intrinsics& k) {
       k.fx = k.fy = p[0], k.cx = p[1], k.cy = p[2], k.k1 = p[3];
       return true;
     }},
    {"RADIAL", 5, "f, cx, cy, k1, k2",
     [](const Intrinsics& k, std::vector<double>& p) {
       p = {k.fx, k.cx, k.cy, k.k1, k.k2};
       return k.fx == k.fy && OnlyRadial(k);
     },
     [](const std::vector<double>& p, Intrinsics& k) {
       k.fx = k.fy = p[0], k.cx = p[1], k.cy = p[2], k.k1 = p[3], k.k2 = p[4];
       return true;
     }},
    {"OPENCV", 8, "fx, fy, cx, cy, k1, k2, p1, p2",
     [](const Intrinsics& k, std::vector<double>& p) {
       p = {k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2};
       return k.k3 == 0;
     },
     [](const std::vector<double>& p, Intrinsics& k) {
       k.fx = p[0], k.fy = p[1], k.cx = p[2], k.cy = p[3];
       k.k1 = p[4], k.k2 = p[5], k.p1 = p[6], k.p2 = p[7];
       return true;
     }},
    // The radial factor is (1 + k1 r2 + k2 r4 + k3 r6) / (1 + k4 r2 + k5 r4 + k6 r6): with
    // k4 = k5 = k6 = 0 it is OpenCV's five-term model, ours.
    {"FULL_OPENCV", 12, "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6",
     [](const Intrinsics& k, std::vector<double>& p) {
       p = {k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2, k.k3, 0, 0, 0};
       return true;
     },
     [](const std::vector<double>& p, Intrinsics& k) {
       k.fx = p[0], k.fy = p[1], k.cx = p[2], k.cy = p[3];
       k.k1 = p[4], k.k2 = p[5], k.p1 = p[6], k.p2 = p[7], k.k3 = p[8];
       return p[9] == 0 && p[10] == 0 && p[11] == 0;
     }},
};

// A quaternion holds only rotations: a matrix given to a few digits (Middlebury's, 1e-6) is
// written as the rotation nearest it (U V^T of its SVD), not whatever a quaternion formula makes of it.
Mat3 NearestRotation(const Mat3& m) {
  const Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) r = svd.matrixU() * Eigen::Vector3d(1, 1, -1).asDiagonal() * svd.matrixV().transpose();
  return r;
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Lines of a text file without comments and blank lines, with their line numbers; a model file
// keeps the line after an image's line (its 2D points, often empty) as it is.
struct TextLine {
  int number;
  std::string text;
};

std::vector<TextLine> ReadLines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open", Code::kNotFound);
  std::vector<TextLine> lines;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back({n, line});
  }
  return lines;
}

bool IsBlankOrComment(const std::string& s) {
  const std::size_t p = s.find_first_not_of(" \t");
  return p == std::string::npos || s[p] == '#';
}

std::vector<std::string> Words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string x; in >> x;) w.push_back(x);
  return w;
}

double ToNumber(const std::string& s, const std::string& where) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v))
    throw Error(where + ": \"" + s + "\" is not a number");
  return v;
}

std::uint64_t ToId(const std::string& s, const std::string& where) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || s[0] == '-') throw Error(where + ": \"" + s + "\" is not an id");
  return v;
}

std::vector<ColmapCamera> ReadCameras(const std::string& path) {
  std::vector<ColmapCamera> cams;
  std::map<std::uint32_t, int> seen;
  for (const TextLine& l : ReadLines(path)) {
    if (IsBlankOrComment(l.text)) continue;
    const std::string where = path + " line " + std::to_string(l.number);
    const std::vector<std::string> w = Words(l.text);
    if (w.size() < 4) throw Error(where + ": expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
    ColmapCamera c;
    c.id = static_cast<std::uint32_t>(ToId(w[0], where));
    c.model = w[1];
    c.width = static_cast<int>(ToNumber(w[2], where));
    c.height = static_cast<int>(ToNumber(w[3], where));
    if (c.width <= 0 || c.height <= 0) throw Error(where + ": image size must be positive");
    const ColmapCameraModel* m = FindColmapCameraModel(c.model);
    if (!m)
      throw Error(where + ": camera model " + c.model +
                      " is not read here (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV)",
                  Code::kUnsupported);
    if (static_cast<int>(w.size()) != 4 + m->params)
      throw Error(where + ": " + c.model + " takes " + std::to_string(m->params) + " params (" + m->order +
                  "), the line has " + std::to_string(w.size() - 4));
    for (std::size_t i = 4; i < w.size(); ++i) c.params.push_back(ToNumber(w[i], where));
    if (auto [it, fresh] = seen.emplace(c.id, l.number); !fresh)
      throw Error(where + ": camera " + w[0] + " listed twice (also line " + std::to_string(it->second) + ")");
    cams.push_back(std::move(c));
  }
  return cams;
}

std::vector<ColmapImage> ReadImages(const std::string& path) {
  const std::vector<TextLine> lines = ReadLines(path);
  std::vector<ColmapImage> images;
  std::map<std::uint32_t, int> seen;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const TextLine& l = lines[i];
    if (IsBlankOrComment(l.text)) continue;
    const std::string where = path + " line " + std::to_string(l.number);
    const std::vector<std::string> w = Words(l.text);
    if (w.size() != 10)
      throw Error(where + ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 fields), got " +
                  std::to_string(w.size()));
    ColmapImage im;
    im.id = static_cast<std::uint32_t>(ToId(w[0], where));
    Eigen::Quaterniond q(ToNumber(w[1], where), ToNumber(w[2], where), ToNumber(w[3], where), ToNumber(w[4], where));
    if (std::abs(q.norm() - 1.0) > 1e-3) throw Error(where + ": quaternion norm " + Num(q.norm()) + " is not 1");
    q.normalize();
    im.cam_from_world.linear() = q.toRotationMatrix();
    im.cam_from_world.translation() = Vec3(ToNumber(w[5], where), ToNumber(w[6], where), ToNumber(w[7], where));
    im.camera_id = static_cast<std::uint32_t>(ToId(w[8], where));
    im.name = w[9];
    if (auto [it, fresh] = seen.emplace(im.id, l.number); !fresh)
      throw Error(where + ": image " + w[0] + " listed twice (also line " + std::to_string(it->second) + ")");
    images.push_back(std::move(im));
    ++i;  // the image's 2D points line: not used (the poses are what is imported)
  }
  return images;
}

std::vector<ColmapPoint> ReadPoints(const std::string& path) {
  std::vector<ColmapPoint> points;
  for (const TextLine& l : ReadLines(path)) {
    if (IsBlankOrComment(l.text)) continue;
    const std::string where = path + " line " + std::to_string(l.number);
    const std::vector<std::string> w = Words(l.text);
    if (w.size() < 8 || (w.size() - 8) % 2 != 0)
      throw Error(where + ": expected POINT3D_ID X Y Z R G B ERROR TRACK[] (pairs)");
    ColmapPoint p;
    p.id = ToId(w[0], where);
    p.xyz = Vec3(ToNumber(w[1], where), ToNumber(w[2], where), ToNumber(w[3], where));
    for (int c = 0; c < 3; ++c) {
      const double v = ToNumber(w[4 + c], where);
      if (v < 0 || v > 255) throw Error(where + ": colour " + w[4 + c] + " is not 0..255");
      p.rgb[c] = static_cast<std::uint8_t>(v);
    }
    p.error = ToNumber(w[7], where);
    points.push_back(p);
  }
  return points;
}

}  // namespace

const std::vector<ColmapCameraModel>& ColmapCameraModels() { return kModels; }

const ColmapCameraModel* FindColmapCameraModel(const std::string& name) {
  for (const ColmapCameraModel& m : kModels)
    if (name == m.name) return &m;
  return nullptr;
}

const ColmapCameraModel& ColmapModelFor(const Intrinsics& k) {
  return *FindColmapCameraModel(k.k3 == 0 ? "OPENCV" : "FULL_OPENCV");
}

const ColmapCamera* ColmapModel::Camera(std::uint32_t id) const {
  for (const ColmapCamera& c : cameras)
    if (c.id == id) return &c;
  return nullptr;
}

Intrinsics ColmapIntrinsics(const ColmapCamera& camera) {
  const ColmapCameraModel* m = FindColmapCameraModel(camera.model);
  if (!m || static_cast<int>(camera.params.size()) != m->params)
    throw Error("camera " + std::to_string(camera.id) + ": model " + camera.model + " with " +
                    std::to_string(camera.params.size()) + " params is not read here",
                Code::kUnsupported);
  Intrinsics k;
  k.width = camera.width;
  k.height = camera.height;
  if (!m->to_intrinsics(camera.params, k))
    throw Error("camera " + std::to_string(camera.id) + ": " + camera.model +
                    " with k4, k5 or k6 != 0 (a rational lens model; ours has k1, k2, k3, p1, p2 only)",
                Code::kUnsupported);
  if (!(k.fx > 0 && k.fy > 0)) throw Error("camera " + std::to_string(camera.id) + ": focal length <= 0");
  return k;
}

void WriteColmapText(const std::string& dir, const ColmapModel& model) {
  std::string cams = "# Camera list with one line of data per camera:\n"
                     "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                     "# Number of cameras: " + std::to_string(model.cameras.size()) + "\n";
  for (const ColmapCamera& c : model.cameras) {
    cams += std::to_string(c.id) + " " + c.model + " " + std::to_string(c.width) + " " + std::to_string(c.height);
    for (double p : c.params) cams += " " + Num(p);
    cams += "\n";
  }
  std::string imgs = "# Image list with two lines of data per image:\n"
                     "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
                     "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
                     "# Number of images: " + std::to_string(model.images.size()) + "\n";
  for (const ColmapImage& im : model.images) {
    Eigen::Quaterniond q(NearestRotation(im.cam_from_world.linear()));
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    const Vec3& t = im.cam_from_world.translation();
    imgs += std::to_string(im.id) + " " + Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " + Num(q.z()) + " " +
            Num(t.x()) + " " + Num(t.y()) + " " + Num(t.z()) + " " + std::to_string(im.camera_id) + " " + im.name +
            "\n\n";
  }
  std::string pts = "# 3D point list with one line of data per point:\n"
                    "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
                    "# Number of points: " + std::to_string(model.points.size()) + "\n";
  for (const ColmapPoint& p : model.points)
    pts += std::to_string(p.id) + " " + Num(p.xyz.x()) + " " + Num(p.xyz.y()) + " " + Num(p.xyz.z()) + " " +
           std::to_string(p.rgb[0]) + " " + std::to_string(p.rgb[1]) + " " + std::to_string(p.rgb[2]) + " " +
           Num(p.error) + "\n";
  ThrowIfError(WriteFileAtomic(dir + "/cameras.txt", cams));
  ThrowIfError(WriteFileAtomic(dir + "/images.txt", imgs));
  ThrowIfError(WriteFileAtomic(dir + "/points3D.txt", pts));
}

ColmapModel ReadColmapText(const std::string& dir, bool read_points) {
  ColmapModel m;
  m.cameras = ReadCameras(dir + "/cameras.txt");
  m.images = ReadImages(dir + "/images.txt");
  for (const ColmapImage& im : m.images)
    if (!m.Camera(im.camera_id))
      throw Error(dir + "/images.txt: image " + std::to_string(im.id) + " (" + im.name + ") names camera " +
                  std::to_string(im.camera_id) + ", which cameras.txt does not list");
  std::ifstream probe(dir + "/points3D.txt");
  if (read_points && probe) m.points = ReadPoints(dir + "/points3D.txt");
  return m;
}

}  // namespace er
