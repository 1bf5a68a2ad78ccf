// --format colmap: OUT/sparse/0/{cameras,images,points3D}.txt and OUT/images/, COLMAP's project
// layout. World units stay metres (COLMAP has none).
#include <algorithm>
#include <cmath>

#include "common/atomic_file.h"
#include "common/frame_photometry.h"
#include "host/export/colmap_model.h"
#include "host/export/export_formats.h"
#include "host/export/export_frames.h"

namespace er {
namespace {

// The point's colour: the vertex colour (linear, shown as is), else the laser reflectance as grey.
void PointColour(const TriMesh& mesh, std::size_t v, std::uint8_t rgb[3]) {
  float c[3] = {0.5f, 0.5f, 0.5f};
  if (!mesh.colours.empty())
    for (int k = 0; k < 3; ++k) c[k] = mesh.colours[v][k];
  else if (!mesh.reflectance.empty())
    c[0] = c[1] = c[2] = mesh.reflectance[v];
  for (int k = 0; k < 3; ++k) rgb[k] = static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(c[k], 0.0f, 1.0f)));
}

}  // namespace

nlohmann::json WriteColmapExport(const ExportInputs& in, const std::string& out) {
  const std::vector<std::string> names = ExportedImageNames(in.poses);
  std::vector<Intrinsics> intrinsics;
  const std::vector<std::size_t> camera_of = DistinctCameras(in.poses, intrinsics);
  ColmapModel m;
  nlohmann::json models = nlohmann::json::array();
  for (std::size_t c = 0; c < intrinsics.size(); ++c) {
    const ColmapCameraModel& model = ColmapModelFor(intrinsics[c]);
    ColmapCamera cam;
    cam.id = static_cast<std::uint32_t>(c + 1);
    cam.model = model.name;
    cam.width = intrinsics[c].width;
    cam.height = intrinsics[c].height;
    model.from_intrinsics(intrinsics[c], cam.params);
    m.cameras.push_back(cam);
    models.push_back(model.name);
  }
  for (std::size_t i = 0; i < in.poses.frames.size(); ++i) {
    ColmapImage im;
    im.id = static_cast<std::uint32_t>(i + 1);
    im.cam_from_world = in.poses.frames[i].cam_from_world;
    im.camera_id = static_cast<std::uint32_t>(camera_of[i] + 1);
    im.name = names[i];
    m.images.push_back(im);
  }
  for (std::size_t v = 0; v < in.mesh.vertices.size(); ++v) {
    ColmapPoint p;
    p.id = v + 1;
    p.xyz = in.mesh.vertices[v].cast<double>();
    PointColour(in.mesh, v, p.rgb);
    m.points.push_back(p);
  }
  const std::string sparse = out + "/sparse/0";
  ThrowIfError(MakeDirs(sparse));
  WriteColmapText(sparse, m);
  Photometry photometry;
  ThrowIfError(FolderPhotometry(in.dataset, photometry));
  CopyFrameImages(in.dataset, in.poses, names, out + "/images", photometry);
  return {{"model", sparse}, {"images", m.images.size()}, {"cameras", m.cameras.size()},
          {"camera_models", models}, {"points", m.points.size()}};
}

}  // namespace er
