#include "host/hull/hull_views.h"

#include <filesystem>
#include <map>

#include "common/dataset.h"
#include "common/dataset_tags.h"
#include "common/frame_photometry.h"
#include "common/json_reader.h"
#include "common/poses.h"

namespace er {

std::string DefaultPosesPath(const std::string& dataset) {
  const std::string aligned = dataset + "/etex/poses.json";
  if (std::filesystem::exists(aligned)) return aligned;
  return dataset + "/ground_truth/poses.json";
}

namespace {

// seq -> good silhouette, from an import's record; empty when the data set has no such list.
std::map<std::uint64_t, bool> GoodSilhouettes(const std::string& dataset) {
  std::map<std::uint64_t, bool> good;
  nlohmann::json cap;
  if (!ReadJsonFile(dataset + "/" + kCaptureFile, cap).ok() || !cap.is_object()) return good;
  const auto it = cap.find("import");
  if (it == cap.end() || !it->is_object() || !it->value("has_good_silhouette_list", false)) return good;
  for (const auto& f : it->value("files", nlohmann::json::array()))
    if (f.is_object() && f.contains("seq") && f["seq"].is_number_unsigned())
      good[f["seq"].get<std::uint64_t>()] = f.value("good_silhouette", false);
  return good;
}

}  // namespace

std::vector<HullView> LoadHullViews(const std::string& dataset, const std::string& poses_path,
                                    const SilhouetteOptions& sil, bool all_views, const BackdropFrames* backdrop,
                                    const BackdropOptions& bo) {
  ThrowIfError(sil.Check());
  ThrowIfError(bo.Check());
  // The frames' lights and tagged angles, and their photometry, for the backdrop.
  Dataset ds;
  Photometry photometry;
  std::map<std::uint64_t, const FrameTag*> tag_of;
  if (backdrop) {
    ThrowIfError(OpenDataset(dataset, ds, /*check=*/false));
    ThrowIfError(DatasetPhotometry(ds, photometry));
    for (const FrameTag& t : ds.tags) tag_of[t.seq] = &t;
  }
  if (!PathExists(poses_path))
    throw Error(poses_path + ": no poses file (give --poses, or run etex align)", Code::kNotFound);
  PosesFile poses;
  ThrowIfError(ReadPoses(poses_path, poses));
  if (poses.frames.empty()) throw Error(poses_path + ": no frames");
  const std::map<std::uint64_t, bool> good = all_views ? std::map<std::uint64_t, bool>{} : GoodSilhouettes(dataset);
  std::vector<HullView> views;
  for (const FramePose& f : poses.frames) {
    HullView v;
    v.seq = f.seq;
    v.file = f.file;
    v.intrinsics = f.intrinsics;
    v.cam_from_world = f.cam_from_world;
    const std::string path = dataset + "/" + f.file;
    RgbImage img;
    if (Status s = ReadPng(path, img); !s.ok())
      throw Error(poses_path + ": frame seq " + std::to_string(f.seq) + ": " + s.message(), s.code());
    if (img.width != f.intrinsics.width || img.height != f.intrinsics.height)
      throw Error(path + ": image is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                  " but its intrinsics in " + poses_path + " say " + std::to_string(f.intrinsics.width) + "x" +
                  std::to_string(f.intrinsics.height));
    if (backdrop) {
      const auto t = tag_of.find(f.seq);
      if (t == tag_of.end()) throw Error(dataset + ": frame seq " + std::to_string(f.seq) + " has no tag", Code::kNotFound);
      ThrowIfError(CorrectFrame(photometry, img).Prefixed(path));
      v.silhouette = BackdropSilhouette(img, backdrop->Nearest(t->second->light_id, t->second->commanded_angle_deg), bo);
    } else {
      v.silhouette = ExtractSilhouette(img, sil);
    }
    if (auto it = good.find(f.seq); it != good.end()) v.carve = it->second;
    views.push_back(std::move(v));
  }
  return views;
}

}  // namespace er
