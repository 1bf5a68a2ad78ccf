#include "host/cells/cell_frames.h"

#include <map>
#include <set>

#include "common/dataset.h"
#include "common/frame_photometry.h"
#include "common/log.h"
#include "common/poses.h"

namespace er {

std::vector<CellFrame> LoadCellFrames(const std::string& dataset_dir, const std::string& poses_path,
                                      int light_id) {
  Dataset ds;
  ThrowIfError(OpenDataset(dataset_dir, ds, /*check=*/false));
  PosesFile poses;
  ThrowIfError(ReadPoses(poses_path, poses));
  auto photometry = std::make_shared<Photometry>();
  ThrowIfError(DatasetPhotometry(ds, *photometry));
  std::map<std::uint64_t, const FramePose*> by_seq;
  for (const FramePose& p : poses.frames) by_seq[p.seq] = &p;

  const std::vector<const FrameTag*> tags = ds.Frames(Pass::kColour, -1);
  std::set<int> lights;
  for (const FrameTag* t : tags) lights.insert(t->light_id);
  if (light_id == -1) {
    if (lights.size() > 1)
      throw Error(dataset_dir + ": colour frames under several lights; choose one with --light");
    if (!lights.empty()) light_id = *lights.begin();
  }
  std::vector<CellFrame> out;
  int without_pose = 0;
  for (const FrameTag* t : tags) {
    if (light_id != kAllLights && t->light_id != light_id) continue;
    auto it = by_seq.find(t->seq);
    if (it == by_seq.end()) {
      ++without_pose;
      continue;
    }
    CellFrame f;
    f.seq = t->seq;
    f.file = FrameFileName(*t);
    f.image_path = ds.PathOf(*t);
    f.light_id = t->light_id;
    f.table_angle_deg = it->second->table_angle_deg;
    f.cam_from_world = it->second->cam_from_world;
    f.intrinsics = it->second->intrinsics;
    f.photometry = photometry;
    out.push_back(std::move(f));
  }
  if (without_pose > 0)
    Log("cells")->warn("{} colour frames of {} have no pose in {}: skipped", without_pose,
                       light_id == kAllLights ? std::string("any light") : "light " + std::to_string(light_id),
                       poses_path);
  if (out.empty())
    throw Error(dataset_dir + ": no colour frames of " +
                    (light_id == kAllLights ? std::string("any light") : "light " + std::to_string(light_id)) +
                    " with a pose in " + poses_path, Code::kNotFound);
  return out;
}

RgbImage LoadFrameImage(const CellFrame& f) {
  RgbImage img;
  ThrowIfError(ReadPng(f.image_path, img));
  if (img.width != f.intrinsics.width || img.height != f.intrinsics.height)
    throw Error(f.image_path + ": " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                    " image, intrinsics say " + std::to_string(f.intrinsics.width) + "x" +
                    std::to_string(f.intrinsics.height), Code::kDataLoss);
  if (f.photometry) ThrowIfError(CorrectFrame(*f.photometry, img).Prefixed(f.image_path));
  return img;
}

}  // namespace er
