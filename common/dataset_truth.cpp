#include "common/dataset_truth.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include "common/atomic_file.h"
#include "common/dataset.h"
#include "common/dataset_json.h"
#include "common/dataset_tags.h"
#include "common/json_reader.h"
#include "common/log.h"
#include "common/poses.h"

namespace er {
namespace fs = std::filesystem;
namespace {

// capture_ns -> index into the truth array.
Status IndexTruth(const std::string& path, const char* array_key, nlohmann::json& doc,
                  std::map<std::int64_t, std::size_t>& index) {
  ER_RETURN_IF_ERROR(ReadJsonFile(path, doc));
  if (!doc.is_object() || !doc.contains(array_key) || !doc[array_key].is_array())
    return {Code::kInvalidArgument,
            path + ": $." + array_key + ": expected an array of truth records"};
  const nlohmann::json& arr = doc[array_key];
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const auto& e = arr[i];
    if (!e.is_object() || !e.contains("capture_ns") || !e["capture_ns"].is_number_integer())
      return {Code::kInvalidArgument, path + ": $." + array_key + "[" + std::to_string(i) +
                                          "].capture_ns: expected an integer"};
    index[e["capture_ns"].get<std::int64_t>()] = i;
  }
  return Status::Ok();
}

double TrueAngle(const nlohmann::json& e) {
  auto it = e.find("table_angle_deg");
  return it != e.end() && it->is_number() ? it->get<double>() : 0.0;
}

nlohmann::json AngleRecord(const FrameTag& t, double true_deg) {
  return {{"seq", t.seq},
          {"pass", PassName(t.pass)},
          {"step_index", t.step_index},
          {"commanded_deg", t.commanded_angle_deg},
          {"measured_deg", t.measured_angle_deg},
          {"true_deg", true_deg}};
}

}  // namespace

Status WriteDerivedGroundTruth(const std::string& capture_dir) {
  const std::string gt = capture_dir + "/ground_truth";
  const std::string cam_path = gt + "/camera_truth.json";
  const std::string scan_path = gt + "/scanner_truth.json";
  const bool have_cam = PathExists(cam_path);
  const bool have_scan = PathExists(scan_path);
  if (!have_cam && !have_scan) return Status::Ok();

  nlohmann::json cam_doc, scan_doc;
  std::map<std::int64_t, std::size_t> cam_index, scan_index;
  if (have_cam) ER_RETURN_IF_ERROR(IndexTruth(cam_path, "frames", cam_doc, cam_index));
  if (have_scan) ER_RETURN_IF_ERROR(IndexTruth(scan_path, "scans", scan_doc, scan_index));

  TagLines lines;
  if (Status s = ReadTagLines(capture_dir + "/" + kTagsFile, lines);
      !s.ok() && s.code() != Code::kNotFound)
    return s;
  std::vector<FrameTag> tags;
  for (TagLine& l : lines.tags) tags.push_back(std::move(l.tag));
  std::sort(tags.begin(), tags.end(),
            [](const FrameTag& a, const FrameTag& b) { return a.seq < b.seq; });

  PosesFile poses;
  nlohmann::json angles = nlohmann::json::array();
  nlohmann::json scans = nlohmann::json::array();
  nlohmann::json unmatched = nlohmann::json::array();
  for (const FrameTag& t : tags) {
    const bool camera_frame = t.pass != Pass::kRange;
    if (camera_frame ? !have_cam : !have_scan) continue;
    const auto& index = camera_frame ? cam_index : scan_index;
    auto it = index.find(t.capture_ns);
    if (it == index.end()) {
      unmatched.push_back(t.seq);
      continue;
    }
    const std::string where = camera_frame ? cam_path + ": $.frames[" : scan_path + ": $.scans[";
    const std::string at = where + std::to_string(it->second) + "]";
    const nlohmann::json& e =
        camera_frame ? cam_doc["frames"][it->second] : scan_doc["scans"][it->second];
    const double true_deg = TrueAngle(e);
    angles.push_back(AngleRecord(t, true_deg));
    if (!camera_frame) {
      Pose3 scanner_from_world;
      ER_RETURN_IF_ERROR(PoseFromJson(json::Field(e, "scanner_from_world"),
                                      scanner_from_world, at + ".scanner_from_world"));
      scans.push_back({{"seq", t.seq},
                       {"file", FrameFileName(t)},
                       {"scanner_from_world", PoseToJson(scanner_from_world)}});
    } else if (t.pass == Pass::kColour) {
      FramePose f;
      f.seq = t.seq;
      f.file = FrameFileName(t);
      f.light_id = t.light_id;
      f.table_angle_deg = true_deg;
      ER_RETURN_IF_ERROR(PoseFromJson(json::Field(e, "cam_from_world"),
                                      f.cam_from_world, at + ".cam_from_world"));
      ER_RETURN_IF_ERROR(IntrinsicsFromJson(json::Field(e, "intrinsics"),
                                            f.intrinsics, at + ".intrinsics"));
      poses.frames.push_back(std::move(f));
    }
  }
  if (!unmatched.empty())
    Log("dataset")->warn("{}: {} frame(s) have no ground-truth record with their capture_ns "
                         "(first seq {})",
                         capture_dir, unmatched.size(), unmatched.front().get<std::uint64_t>());
  if (have_cam) {
    poses.extra = {{"source", "ground truth recorded by the simulated rig"},
                   {"unmatched_seqs", unmatched}};
    ER_RETURN_IF_ERROR(WritePoses(gt + "/poses.json", poses));
  }
  ER_RETURN_IF_ERROR(WriteFileAtomic(gt + "/table_angles.json",
                                     nlohmann::json{{"frames", angles}}.dump(1) + "\n"));
  if (have_scan)
    ER_RETURN_IF_ERROR(WriteFileAtomic(gt + "/range_poses.json",
                                       nlohmann::json{{"scans", scans}}.dump(1) + "\n"));
  return Status::Ok();
}

}  // namespace er
