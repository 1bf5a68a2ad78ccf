#include "host/import/range_dataset.h"

#include <cctype>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/crc32c.h"
#include "common/dataset.h"
#include "common/frame_tag.h"
#include "common/log.h"
#include "common/status.h"

namespace er {

namespace fs = std::filesystem;

std::string ImportSessionId(const std::string& prefix, const std::string& out) {
  std::string name = fs::path(out).lexically_normal().filename().string();
  if (name.empty() || name == ".")
    name = fs::path(out).lexically_normal().parent_path().filename().string();
  std::string id = prefix + "-";
  for (char c : name)
    id += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return id;
}

void WriteRangeDataset(const std::string& out, const std::string& session_id,
                       const std::vector<ImportedScan>& scans, nlohmann::json import,
                       const nlohmann::json* calibration) {
  if (scans.empty()) throw Error("nothing to import");
  std::error_code ec;
  if (fs::exists(fs::path(out) / kCaptureFile, ec) || fs::exists(fs::path(out) / kTagsFile, ec))
    throw Error(out + ": already holds a capture; import into a new folder");
  ThrowIfError(MakeDirs(out + "/range"));
  std::string tags;
  nlohmann::json files = nlohmann::json::array();
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const ImportedScan& s = scans[i];
    FrameTag t;
    t.session_id = session_id;
    t.seq = i + 1;
    t.pass = Pass::kRange;
    t.laser = s.laser;
    t.laser_on = true;
    t.step_index = static_cast<int>(i);
    t.commanded_angle_deg = s.angle_deg.value_or(0.0);
    t.measured_angle_deg = s.angle_deg.value_or(0.0);
    t.device = "import:" + import.value("format", std::string("?"));
    t.pixel_format = s.pixel_format;
    t.width = s.width;
    t.height = s.height;
    t.payload_crc32c = Crc32c(0, s.bytes.data(), s.bytes.size());
    ThrowIfError(WriteFileAtomic(out + "/" + FrameFileName(t), s.bytes));
    tags += t.ToJson().dump() + "\n";
    files.push_back({{"seq", t.seq},
                     {"source", fs::absolute(s.source).lexically_normal().string()},
                     {"angle_known", s.angle_deg.has_value()}});
  }
  import["files"] = files;
  const std::uint64_t n = scans.size();
  const double step = n > 1 && scans[0].angle_deg && scans[1].angle_deg
                          ? *scans[1].angle_deg - *scans[0].angle_deg
                          : 0.0;
  const nlohmann::json counts = {{"range", n}, {"colour", 0}, {"calibration", 0}};
  nlohmann::json capture = {
      {"session_id", session_id},
      {"profile", "import-" + import.value("format", std::string("?"))},
      {"rig_name", "import"},
      {"started_unix_ms", 0},
      {"passes",
       {{{"pass", "range"}, {"count", n}, {"lights", nlohmann::json::array()},
         {"start_deg", scans[0].angle_deg.value_or(0.0)}, {"step_deg", step}}}},
      {"status", "complete"},
      {"start_seq", 0},
      {"attachments", nlohmann::json::array()},
      {"end", {{"seq", n + 1}, {"status", "complete"}, {"reason", ""}, {"messages", n + 2},
               {"frames", counts}}},
      {"received", counts},
      {"import", import}};
  // No rig ran this capture: the rig-config says so; there is no scanner_from_table (the axis,
  // when known, is in capture.json's import record).
  const nlohmann::json rig = {{"name", "import"}, {"imported", true}};
  const nlohmann::json calib =
      calibration ? *calibration
                  : nlohmann::json{{"note", "imported scans: no rig calibration; see capture.json "
                                            "\"import\" for the table axis"}};
  ThrowIfError(WriteFileAtomic(out + "/" + kRigConfigFile, rig.dump(1) + "\n"));
  ThrowIfError(WriteFileAtomic(out + "/" + kCalibrationFile, calib.dump(1) + "\n"));
  ThrowIfError(WriteFileAtomic(out + "/" + kTagsFile, tags));
  ThrowIfError(WriteFileAtomic(out + "/" + kCaptureFile, capture.dump(1) + "\n"));
  Log("import")->info("{}: {} scans into {}", import.value("format", std::string("?")), n, out);
}

}  // namespace er
