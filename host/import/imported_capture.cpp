#include "host/import/imported_capture.h"

#include <filesystem>

#include "common/atomic_file.h"
#include "common/crc32c.h"
#include "common/dataset.h"
#include "common/frame_tag.h"
#include "common/poses.h"
#include "common/status.h"

namespace er {
namespace fs = std::filesystem;

void CheckImportTarget(const std::string& out) {
  std::error_code ec;
  if (fs::exists(fs::path(out) / kCaptureFile, ec) || fs::exists(fs::path(out) / kTagsFile, ec))
    throw Error(out + ": already holds a capture; import into a new folder");
}

void WriteImportedCapture(const std::string& out, const ImportedCapture& c) {
  if (c.views.empty()) throw Error("import: no views");
  ThrowIfError(MakeDirs(out + "/colour"));
  ThrowIfError(MakeDirs(out + "/ground_truth"));
  std::string tags;
  PosesFile poses;
  for (std::size_t i = 0; i < c.views.size(); ++i) {
    const ImportedView& v = c.views[i];
    FrameTag t;
    t.session_id = c.session;
    t.seq = i + 1;
    t.pass = Pass::kColour;
    t.light_id = 0;
    t.step_index = static_cast<int>(i);
    t.commanded_angle_deg = v.table_angle_deg;
    t.measured_angle_deg = v.table_angle_deg;
    t.device = c.format + ":" + v.source;
    t.pixel_format = "RGB24";
    t.width = v.image.width;
    t.height = v.image.height;
    t.payload_crc32c = Crc32c(0, v.image.data.data(), v.image.data.size());
    ThrowIfError(WritePng(out + "/" + FrameFileName(t), v.image));
    tags += t.ToJson().dump() + "\n";

    FramePose f;
    f.seq = t.seq;
    f.file = FrameFileName(t);
    f.light_id = 0;
    f.table_angle_deg = v.table_angle_deg;
    f.cam_from_world = v.cam_from_world;
    f.intrinsics = v.intrinsics;
    poses.frames.push_back(f);
  }
  poses.extra = c.poses_extra;
  ThrowIfError(WritePoses(out + "/ground_truth/poses.json", poses));

  const std::uint64_t n = c.views.size();
  const double step = n > 1 ? c.views[1].table_angle_deg - c.views[0].table_angle_deg : 0.0;
  nlohmann::json import_info = c.import_info;
  import_info["format"] = c.format;
  nlohmann::json capture = {
      {"session_id", c.session},
      {"profile", "import-" + c.format},
      {"rig_name", c.format},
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
  nlohmann::json rig = {{"name", c.format}, {"imported", true}};
  nlohmann::json calib = {{"camera", {{"intrinsics", IntrinsicsToJson(poses.frames[0].intrinsics)}}},
                          {"note", "per-frame cameras are in ground_truth/poses.json"}};
  ThrowIfError(WriteFileAtomic(out + "/" + kRigConfigFile, rig.dump(1) + "\n"));
  ThrowIfError(WriteFileAtomic(out + "/" + kCalibrationFile, calib.dump(1) + "\n"));
  ThrowIfError(WriteFileAtomic(out + "/" + kTagsFile, tags));
  ThrowIfError(WriteFileAtomic(out + "/" + kCaptureFile, capture.dump(1) + "\n"));
}

}  // namespace er
