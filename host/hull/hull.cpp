#include "host/hull/hull.h"

#include <memory>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "common/log.h"
#include "host/hull/hull_views.h"
#include "host/hull/project_mesh.h"

namespace er {

Status HullOptions::Check() const {
  ER_RETURN_IF_ERROR(silhouette.Check());
  ER_RETURN_IF_ERROR(surface.Check());
  if (voxels < 8 || voxels > 1024) return {Code::kInvalidArgument, "voxels must be in [8, 1024], got " + std::to_string(voxels)};
  if (!(margin_voxels >= 1 && 2 * margin_voxels < voxels - 4))
    return {Code::kInvalidArgument, "margin_voxels must be >= 1 and leave room in the grid"};
  if (!(truncation_voxels >= 1 && truncation_voxels <= 50))
    return {Code::kInvalidArgument, "truncation_voxels must be in [1, 50]"};
  if (coarse_cells < 8 || coarse_cells > 256) return {Code::kInvalidArgument, "coarse_cells must be in [8, 256]"};
  return Status::Ok();
}

nlohmann::json HullResult::ToJson() const {
  nlohmann::json per_view = nlohmann::json::array();
  for (const HullViewScore& v : views)
    per_view.push_back({{"seq", v.seq}, {"file", v.file}, {"carved", v.carved}, {"iou", v.iou}});
  const auto vec = [](const Vec3& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); };
  return {{"poses", poses_path},
          {"voxels", {{"grid", grid}, {"total", std::size_t(grid) * grid * grid}, {"inside", voxels_inside},
                      {"voxel_m", voxel}}},
          {"box", {{"lo", vec(box.lo)}, {"hi", vec(box.hi)}}},
          {"vertices", mesh.vertices.size()},
          {"triangles", mesh.faces.size()},
          {"views", per_view},
          {"mean_iou", mean_iou},
          {"min_iou", min_iou},
          {"mean_iou_all_views", mean_iou_all},
          {"min_iou_all_views", min_iou_all},
          {"truth_inside_or_within_voxel", truth_within_voxel < 0 ? nlohmann::json() : nlohmann::json(truth_within_voxel)},
          {"truth_inside", truth_inside < 0 ? nlohmann::json() : nlohmann::json(truth_inside)},
          {"seconds", seconds},
          {"timings", timings}};
}

HullResult BuildHull(const std::string& dataset, const HullOptions& o) {
  ThrowIfError(o.Check());
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto last = t0;
  HullResult r;
  auto lap = [&](const char* name) {
    const auto now = Clock::now();
    r.timings[name] = std::chrono::duration<double>(now - last).count();
    last = now;
  };
  r.poses_path = o.poses.empty() ? DefaultPosesPath(dataset) : o.poses;
  std::unique_ptr<BackdropFrames> backdrop;
  if (!o.backdrop.empty()) backdrop = std::make_unique<BackdropFrames>(o.backdrop);
  const std::vector<HullView> views =
      LoadHullViews(dataset, r.poses_path, o.silhouette, o.all_views, backdrop.get(), o.backdrop_options);
  lap("silhouettes");
  const AlignedBox frustum = FrustumBox(views);
  r.box = CoarseHullBox(views, frustum, o.coarse_cells);
  lap("box");
  const CarveGrid grid = CarveHull(views, r.box, o.voxels, o.margin_voxels, o.truncation_voxels);
  r.grid = grid.n;
  r.voxel = grid.voxel;
  r.voxels_inside = grid.inside;
  lap("carve");
  r.mesh = HullSurface(grid, o.surface);
  lap("surface");

  double sum = 0, sum_all = 0;
  int carved = 0;
  r.min_iou = r.min_iou_all = 1.0;
  for (const HullView& v : views) {
    HullViewScore s{v.seq, v.file, v.carve, MaskIoU(ProjectMeshSilhouette(r.mesh, v.cam_from_world, v.intrinsics), v.silhouette)};
    sum_all += s.iou;
    r.min_iou_all = std::min(r.min_iou_all, s.iou);
    if (v.carve) {
      sum += s.iou;
      r.min_iou = std::min(r.min_iou, s.iou);
      ++carved;
    }
    r.views.push_back(s);
  }
  r.mean_iou = carved ? sum / carved : 0.0;
  r.mean_iou_all = views.empty() ? 0.0 : sum_all / double(views.size());
  // A simulated capture knows its object: how much of the true surface the hull holds.
  const std::string truth_path = dataset + "/ground_truth/mesh.ply";
  TriMesh truth;
  if (std::filesystem::exists(truth_path) && ReadMeshPly(truth_path, truth).ok() && !truth.vertices.empty()) {
    r.truth_within_voxel = FractionInsideOrNear(r.mesh, truth.vertices, r.voxel);
    r.truth_inside = FractionInsideOrNear(r.mesh, truth.vertices, 0.0);
  }
  lap("score");
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  Log("hull")->info("{} views ({} carved), grid {}^3 at {:.3g} mm, {} triangles, IoU mean {:.4f} min {:.4f}, {:.2f} s",
                    views.size(), carved, r.grid, r.voxel * 1e3, r.mesh.faces.size(), r.mean_iou, r.min_iou, r.seconds);
  return r;
}

}  // namespace er
