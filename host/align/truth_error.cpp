#include "host/align/truth_error.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include "host/align/reprojection.h"

namespace er {
namespace {

nlohmann::json Summary(std::vector<double> v) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  double mean = 0;
  for (double e : v) mean += e;
  mean /= v.size();
  const double median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  return {{"mean_px", mean}, {"median_px", median}, {"max_px", v.back()}};
}

}  // namespace

nlohmann::json TruthError::ToJson() const {
  if (!available) return nullptr;
  return {{"frames", after.size()}, {"before", Summary(before)}, {"after", Summary(after)}};
}

TruthError ErrorAgainstTruth(const Dataset& ds, const PosesFile& aligned, const std::vector<Eigen::Vector3f>& vertices) {
  TruthError out;
  const std::string path = ds.dir + "/ground_truth/poses.json";
  if (!std::filesystem::exists(path)) return out;
  PosesFile truth;
  if (!ReadPoses(path, truth).ok()) return out;
  std::map<std::uint64_t, const FramePose*> by_seq;
  for (const FramePose& f : truth.frames) by_seq[f.seq] = &f;
  const nlohmann::json* frames = nullptr;
  if (aligned.extra.contains("alignment") && aligned.extra["alignment"].contains("frames"))
    frames = &aligned.extra["alignment"]["frames"];
  for (std::size_t i = 0; i < aligned.frames.size(); ++i) {
    const FramePose& f = aligned.frames[i];
    auto it = by_seq.find(f.seq);
    if (it == by_seq.end()) return TruthError{};
    const Pose3& t = it->second->cam_from_world;
    out.after.push_back(RmsReprojectionPx(vertices, f.cam_from_world, t, f.intrinsics));
    Pose3 initial;
    if (frames && i < frames->size() && (*frames)[i].contains("initial_cam_from_world") &&
        PoseFromJson((*frames)[i]["initial_cam_from_world"], initial, "initial_cam_from_world").ok())
      out.before.push_back(RmsReprojectionPx(vertices, initial, t, f.intrinsics));
  }
  out.available = !out.after.empty();
  return out;
}

}  // namespace er
