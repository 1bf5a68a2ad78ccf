// --format nerf: OUT/transforms.json in the nerfstudio convention, OUT/images/ and OUT/masks/.
//   camera_model "OPENCV"; fl_x, fl_y, cx, cy, w, h, k1, k2, k3, p1, p2 (ours, unchanged:
//   nerfstudio casts a pixel's ray through its centre, (i + 0.5, j + 0.5), as we do);
//   transform_matrix: camera-to-world with the camera's y and z axes flipped (OpenGL: x right,
//   y up, looking down -z); the world is the object's frame in metres, z along the table axis
//   (nerfstudio's world is z-up too); mask_path: 255 where the mesh is seen, 0 elsewhere.
#include <memory>

#include "common/atomic_file.h"
#include "common/frame_photometry.h"
#include "common/raycast/ray_caster.h"
#include "host/export/export_formats.h"
#include "host/export/export_frames.h"
#include "host/export/silhouette_mask.h"

namespace er {
namespace {

void PutCamera(nlohmann::json& j, const Intrinsics& k) {
  j["fl_x"] = k.fx;
  j["fl_y"] = k.fy;
  j["cx"] = k.cx;
  j["cy"] = k.cy;
  j["w"] = k.width;
  j["h"] = k.height;
  j["k1"] = k.k1;
  j["k2"] = k.k2;
  j["k3"] = k.k3;
  j["p1"] = k.p1;
  j["p2"] = k.p2;
}

nlohmann::json Rows(const Mat4& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

// world_from_cam with OpenGL camera axes from ours (OpenCV's): x kept, y and z negated.
Mat4 NerfTransformMatrix(const Pose3& cam_from_world) {
  Mat4 world_from_cam = cam_from_world.inverse().matrix();
  world_from_cam.col(1) *= -1.0;
  world_from_cam.col(2) *= -1.0;
  return world_from_cam;
}

}  // namespace

nlohmann::json WriteNerfExport(const ExportInputs& in, const std::string& out) {
  const std::vector<std::string> names = ExportedImageNames(in.poses);
  std::vector<Intrinsics> cameras;
  DistinctCameras(in.poses, cameras);
  std::unique_ptr<RayCaster> caster;
  ThrowIfError(RayCaster::Create(in.mesh, caster));
  ThrowIfError(MakeDirs(out + "/masks"));

  nlohmann::json j = {{"camera_model", "OPENCV"}};
  // Shared intrinsics at the top, as nerfstudio reads them; per frame when they differ.
  if (cameras.size() == 1) PutCamera(j, cameras[0]);
  nlohmann::json frames = nlohmann::json::array();
  for (std::size_t i = 0; i < in.poses.frames.size(); ++i) {
    const FramePose& f = in.poses.frames[i];
    nlohmann::json fr = {{"file_path", "images/" + names[i]},
                         {"mask_path", "masks/" + names[i]},
                         {"transform_matrix", Rows(NerfTransformMatrix(f.cam_from_world))}};
    if (cameras.size() > 1) PutCamera(fr, f.intrinsics);
    WriteMaskPng(out + "/masks/" + names[i], SilhouetteMask(*caster, f.cam_from_world, f.intrinsics),
                 f.intrinsics.width, f.intrinsics.height);
    frames.push_back(std::move(fr));
  }
  j["frames"] = std::move(frames);
  Photometry photometry;
  ThrowIfError(FolderPhotometry(in.dataset, photometry));
  CopyFrameImages(in.dataset, in.poses, names, out + "/images", photometry);
  ThrowIfError(WriteFileAtomic(out + "/transforms.json", j.dump(1) + "\n"));
  return {{"transforms", out + "/transforms.json"}, {"images", names.size()}, {"cameras", cameras.size()}};
}

}  // namespace er
