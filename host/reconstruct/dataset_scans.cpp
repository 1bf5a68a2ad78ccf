#include "host/reconstruct/dataset_scans.h"

#include <chrono>
#include <cmath>
#include <set>

#include "common/log.h"
#include "common/mesh.h"
#include "common/range_scan.h"

namespace er {
namespace {

// Kept equal to host/import/range_dataset.h (reconstruct does not depend on import).
constexpr const char* kMeshFrameFormat = "PLY-MESH";

bool Vec3From(const nlohmann::json& j, Eigen::Vector3d& out) {
  if (!j.is_array() || j.size() != 3) return false;
  for (int k = 0; k < 3; ++k) {
    if (!j[k].is_number()) return false;
    out[k] = j[k].get<double>();
  }
  return out.allFinite() && out.norm() > 1e-9;
}

}  // namespace

DatasetScans LoadDatasetScans(const Dataset& d, ReconstructOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  auto log = Log("reconstruct");
  DatasetScans out;
  const std::vector<const FrameTag*> frames = d.Frames(Pass::kRange);
  if (frames.empty()) throw Error(d.dir + ": no range frames in the capture", Code::kNotFound);

  const nlohmann::json import = d.capture.value("import", nlohmann::json::object());
  const std::string scanner = import.value("scanner", std::string("perspective"));
  Pose3 scanner_from_table;
  const bool calibrated =
      d.calibration.contains("scanner") && d.calibration["scanner"].contains("scanner_from_table");
  if (calibrated)
    ThrowIfError(PoseFromJson(d.calibration["scanner"]["scanner_from_table"], scanner_from_table,
                              d.dir + "/calibration.json: scanner.scanner_from_table"));

  // The scanner model decides which way a point's normal must face and what grazing means.
  if (scanner == "parallel") {
    o.scan.perspective = false;
    Eigen::Vector3d v;
    if (Vec3From(import.value("view_direction", nlohmann::json()), v)) o.scan.view_direction = v;
  } else {
    o.scan.perspective = true;  // a rig's scanner: a camera-like grid at the scan origin
  }

  RegistrationOptions& reg = o.registration;
  Eigen::Vector3d axis;
  if (calibrated) {
    // Table +z in the scanner frame and the table origin (on the axis): both known.
    reg.axis = scanner_from_table.linear().col(2);
    reg.axis_point = scanner_from_table.translation();
    reg.try_axis_flip = false;
    out.axis_source = "calibration";
  } else if (Vec3From(import.value("axis_scan", nlohmann::json()), axis)) {
    reg.axis = axis.normalized();
    reg.try_axis_flip = false;
    out.axis_source = "import";
  } else {
    // Unknown: a guess the registration tests both signs of (up in a camera-like scanner, y
    // down, is -y); the reported axis is the one measured from the final poses.
    reg.axis = Eigen::Vector3d(0.0, -1.0, 0.0);
    reg.try_axis_flip = true;
    out.axis_source = "estimated";
  }
  // Frames imported without a table angle (capture.json import.files[].angle_known false).
  std::set<std::uint64_t> unknown_angle;
  for (const auto& f : import.value("files", nlohmann::json::array()))
    if (f.is_object() && !f.value("angle_known", true)) unknown_angle.insert(f.value("seq", 0ull));

  for (const FrameTag* t : frames) {
    const std::string rel = FrameFileName(*t);
    const std::string path = d.PathOf(*t);
    ScanCloud c;
    try {
      if (t->pixel_format == kMeshFrameFormat) {
        TriMesh m;
        ThrowIfError(ReadMeshPly(path, m));
        c = MakeScanCloudFromMesh(m, o.scan);
      } else {
        RangeScan scan;
        ThrowIfError(ReadRangeScanPly(path, scan));
        c = MakeScanCloud(scan, o.scan);
      }
    } catch (const Error& e) {
      const std::string what = e.what();
      throw Error(what.rfind(path, 0) == 0 ? what : path + ": " + what, e.code());
    }
    if (unknown_angle.count(t->seq))
      log->info("{} (no angle): {} points, {} kept", rel, c.grid_points, c.points.size());
    else
      log->info("{} (angle {:.2f}): {} points, {} kept", rel, t->measured_angle_deg,
                c.grid_points, c.points.size());
    out.files.push_back(rel);
    out.angles_deg.push_back(unknown_angle.count(t->seq) ? std::nan("")
                                                         : t->measured_angle_deg);
    out.clouds.push_back(std::move(c));
  }
  if (calibrated) {
    if (!std::isfinite(out.angles_deg[0]))
      throw Error(d.dir + ": the first range frame has no table angle; the calibration places "
                          "the world by it", Code::kInvalidArgument);
    out.world_from_first = (scanner_from_table * TableFromWorld(out.angles_deg[0])).inverse();
    // The table top (world z = 0) in the first scan's frame, where the surface is built.
    const Pose3& w = *out.world_from_first;
    o.surface.floor << w.linear().row(2).transpose(), w.translation().z();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void ToDatasetWorld(const DatasetScans& s, ReconstructResult& r) {
  if (!s.world_from_first) return;
  const Pose3& w = *s.world_from_first;
  for (Pose3& p : r.registration.world_from_scan) p = w * p;
  r.registration.axis = w.linear() * r.registration.axis;
  const Eigen::Matrix3f rot = w.linear().cast<float>();
  for (auto& v : r.mesh.vertices) v = (w * v.cast<double>()).cast<float>();
  for (auto& n : r.mesh.normals) n = rot * n;
}

nlohmann::json DatasetRegistrationJson(const DatasetScans& s, const ReconstructResult& r) {
  nlohmann::json j = RegistrationJson(s.files, r.registration);
  for (std::size_t i = 0; i < j["scans"].size() && i < s.angles_deg.size(); ++i)
    j["scans"][i]["table_angle_deg"] = s.angles_deg[i];
  if (s.world_from_first) {
    j["world"] = "table";
    j["world_note"] = "the rig's world: the table frame at angle 0 (cam_from_world = "
                      "cam_from_table * TableFromWorld(angle)); scan 0 placed by the calibration";
  } else {
    j["world"] = "first_scan";
    j["world_note"] = "the first scan's frame (no scanner_from_table in the calibration)";
  }
  j["axis_source"] = s.axis_source;
  return j;
}

}  // namespace er
