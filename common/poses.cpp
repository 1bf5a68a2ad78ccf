#include "common/poses.h"

#include <set>

#include "common/atomic_file.h"
#include "common/json_reader.h"

namespace er {

Status WritePoses(const std::string& path, const PosesFile& poses) {
  if (!poses.extra.is_null() && !poses.extra.is_object())
    return {Code::kInvalidArgument, path + ": PosesFile::extra must be a JSON object"};
  if (poses.extra.is_object() && poses.extra.contains("frames"))
    return {Code::kInvalidArgument, path + ": PosesFile::extra must not hold \"frames\""};
  nlohmann::json j = poses.extra.is_object() ? poses.extra : nlohmann::json::object();
  nlohmann::json frames = nlohmann::json::array();
  for (const FramePose& f : poses.frames) {
    frames.push_back({{"seq", f.seq},
                      {"file", f.file},
                      {"light_id", f.light_id},
                      {"table_angle_deg", f.table_angle_deg},
                      {"cam_from_world", PoseToJson(f.cam_from_world)},
                      {"intrinsics", IntrinsicsToJson(f.intrinsics)}});
  }
  j["frames"] = std::move(frames);
  return WriteFileAtomic(path, j.dump(1) + "\n");
}

Status ReadPoses(const std::string& path, PosesFile& out) {
  nlohmann::json j;
  ER_RETURN_IF_ERROR(ReadJsonFile(path, j));
  if (!j.is_object()) return {Code::kInvalidArgument, path + ": expected a JSON object"};
  const auto frames_it = j.find("frames");
  if (frames_it == j.end() || !frames_it->is_array())
    return {Code::kInvalidArgument, path + ": $.frames: expected an array of frame poses"};

  PosesFile poses;
  Problems problems;
  std::set<std::uint64_t> seen;
  for (std::size_t i = 0; i < frames_it->size(); ++i) {
    const nlohmann::json& e = (*frames_it)[i];
    const std::string where = "$.frames[" + std::to_string(i) + "]";
    JsonReader r(e, where, problems);
    if (!e.is_object()) continue;
    FramePose f;
    f.seq = static_cast<std::uint64_t>(r.Integer("seq", 0, 0, 1LL << 62, true));
    f.file = r.String("file", "", true);
    f.light_id = static_cast<int>(r.Integer("light_id", -1, -1, 1 << 20));
    f.table_angle_deg = r.Number("table_angle_deg", 0.0, -1e6, 1e6);
    if (const nlohmann::json* p = r.Raw("cam_from_world", true)) {
      Status s = PoseFromJson(*p, f.cam_from_world, where + ".cam_from_world");
      if (!s.ok()) problems.items.push_back(s.message());
    }
    if (const nlohmann::json* k = r.Raw("intrinsics", true)) {
      Status s = IntrinsicsFromJson(*k, f.intrinsics, where + ".intrinsics");
      if (!s.ok()) problems.items.push_back(s.message());
    }
    r.Finish();
    if (r.Has("seq") && !seen.insert(f.seq).second)
      problems.Add(where + ".seq", "seq " + std::to_string(f.seq) + " appears more than once");
    poses.frames.push_back(std::move(f));
  }
  ER_RETURN_IF_ERROR(problems.ToStatus(path));
  poses.extra = nlohmann::json::object();
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "frames") poses.extra[it.key()] = it.value();
  out = std::move(poses);
  return Status::Ok();
}

}  // namespace er
