#include "host/reconstruct/reconstruct.h"

#include <chrono>

#include "common/atomic_file.h"
#include "common/geometry.h"
#include "common/log.h"
#include "host/reconstruct/omp_limit.h"

namespace er {

Status ReconstructOptions::Check() const {
  ER_RETURN_IF_ERROR(scan.Check().Prefixed("scan"));
  ER_RETURN_IF_ERROR(profile.Check().Prefixed("profile"));
  ER_RETURN_IF_ERROR(agreement.Check());
  if (!(agreement_warn > 0.0)) return {Code::kInvalidArgument, "agreement_warn must be > 0"};
  ER_RETURN_IF_ERROR(registration.Check().Prefixed("registration"));
  ER_RETURN_IF_ERROR(surface.Check().Prefixed("surface"));
  return Status::Ok();
}

ReconstructResult Reconstruct(const std::vector<RangeScan>& scans,
                              const std::vector<double>& angles_deg,
                              const ReconstructOptions& o) {
  ThrowIfError(o.Check());
  if (scans.size() != angles_deg.size()) throw Error("one table angle per scan is needed");
  const auto t0 = std::chrono::steady_clock::now();
  auto log = Log("reconstruct");
  std::vector<ScanCloud> clouds;
  clouds.reserve(scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    try {
      clouds.push_back(MakeScanCloud(scans[i], o.scan));
    } catch (const Error& e) {
      throw Error("scan " + std::to_string(i) + ": " + e.what(), e.code());
    }
    const ScanCloud& c = clouds.back();
    log->info("scan {}: {} grid points, {} kept ({} without normal, {} grazing, {} outliers)", i,
              c.grid_points, c.points.size(), c.dropped_no_normal, c.dropped_grazing,
              c.dropped_outliers);
  }
  const double scan_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ReconstructClouds(clouds, angles_deg, o, scan_s);
}

ReconstructResult ReconstructClouds(const std::vector<ScanCloud>& clouds,
                                    const std::vector<double>& angles_deg,
                                    const ReconstructOptions& o, double scan_seconds) {
  ThrowIfError(o.Check());
  if (clouds.size() != angles_deg.size()) throw Error("one table angle per scan is needed");
  if (clouds.empty()) throw Error("no scans to reconstruct from");
  const auto t0 = std::chrono::steady_clock::now();
  auto log = Log("reconstruct");
  ReconstructResult out;
  for (const ScanCloud& c : clouds) out.scan_points.push_back(c.points.size());
  out.scan_seconds = scan_seconds;
  const OmpThreadLimit omp_limit(o.deterministic ? 1 : 0);
  SurfaceOptions surface = o.surface;
  if (o.deterministic) surface.threads = 1;
  out.registration = RegisterScans(clouds, angles_deg, o.registration);
  log->info("registration: {:.2f} s", out.registration.seconds);
  // Scans left unregistered stay out of the surface: merged at a wrong pose they would spoil it.
  std::vector<ScanCloud> placed;
  std::vector<Pose3> world_from_placed;
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    if (out.registration.scans[i].placement == ScanPlacement::kUnregistered) continue;
    placed.push_back(clouds[i]);
    world_from_placed.push_back(out.registration.world_from_scan[i]);
  }
  out.mesh = BuildSurface(placed, world_from_placed, surface, &out.surface);
  log->info("surface: {} triangles, {:.2f} s", out.mesh.faces.size(), out.surface.seconds);
  out.seconds = scan_seconds +
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

nlohmann::json RegistrationJson(const std::vector<std::string>& files,
                                const RegistrationResult& r) {
  nlohmann::json scans = nlohmann::json::array();
  for (std::size_t i = 0; i < r.world_from_scan.size(); ++i) {
    const bool left_out =
        i < r.scans.size() && r.scans[i].placement == ScanPlacement::kUnregistered;
    scans.push_back({{"file", i < files.size() ? files[i] : std::to_string(i)},
                     {"world_from_scan", left_out ? nlohmann::json() : PoseToJson(r.world_from_scan[i])}});
  }
  return {{"scans", scans}};
}

nlohmann::json ScanRegistrationJson(const ScanRegistration& s) {
  nlohmann::json j = {{"placement", ScanPlacementName(s.placement)},
                      {"tagged", s.tagged},
                      {"prior_rejected", s.prior_rejected}};
  if (s.placement == ScanPlacement::kUnregistered) return j;
  j["refined"] = true;  // ICP against the placed scans, the pose graph, the multi-view ICP
  if (s.placement != ScanPlacement::kReference) j["placement_overlap"] = s.placement_overlap;
  if (s.placement == ScanPlacement::kGlobal) {
    j["placed_against"] = s.placed_against;
    j["global_overlap"] = s.global_overlap;
  }
  j["overlap"] = s.overlap;
  j["rms_point_to_plane_m"] = s.rms;
  return j;
}

nlohmann::json ReconstructReportJson(const std::vector<std::string>& files,
                                     const ReconstructResult& r) {
  nlohmann::json j = RegistrationJson(files, r.registration);
  const RegistrationResult& reg = r.registration;
  for (std::size_t i = 0; i < j["scans"].size() && i < r.scan_points.size(); ++i) {
    j["scans"][i]["points"] = r.scan_points[i];
    j["scans"][i]["angle_offset_deg"] = reg.offsets_deg[i];
    if (i < reg.turn_deg.size()) j["scans"][i]["turn_deg"] = reg.turn_deg[i];
    if (i < reg.scans.size()) j["scans"][i]["registration"] = ScanRegistrationJson(reg.scans[i]);
  }
  nlohmann::json checks = nlohmann::json::array();
  for (const PriorCheck& c : reg.prior_checks)
    checks.push_back({{"source", c.source}, {"target", c.target},
                      {"disagreement_deg", c.disagreement_deg},
                      {"global_overlap", c.global_overlap}, {"global_rms_m", c.global_rms},
                      {"confident", c.confident}, {"contradicts", c.contradicts}});
  nlohmann::json left_out = nlohmann::json::array();
  for (std::size_t i = 0; i < reg.scans.size(); ++i)
    if (reg.scans[i].placement == ScanPlacement::kUnregistered)
      left_out.push_back(i < files.size() ? files[i] : std::to_string(i));
  j["registration"] = {{"prior_checks", checks},
                       {"axis_reversed", reg.axis_reversed},
                       {"unregistered", left_out}};
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : r.registration.pairs)
    pairs.push_back({{"source", p.source}, {"target", p.target}, {"neighbours", p.neighbours},
                     {"overlap", p.overlap}, {"rms_point_to_plane_m", p.rms}});
  j["pairs"] = pairs;
  const auto& a = r.registration.axis;
  j["axis"] = {a.x(), a.y(), a.z()};
  const auto& s = r.surface;
  j["mesh"] = {{"vertices", r.mesh.vertices.size()},
               {"triangles", r.mesh.faces.size()},
               {"merged_points", s.merged_points},
               {"poisson_triangles", s.poisson_triangles},
               {"trimmed_vertices", s.trimmed_vertices},
               {"trim_kept", s.trim_kept},
               {"edge_manifold", s.edge_manifold},
               {"vertex_manifold", s.vertex_manifold},
               {"watertight", s.watertight},
               {"self_intersecting", s.self_intersecting},
               {"hole_loops", s.hole_loops},
               {"intersections_repaired", s.intersections_repaired},
               {"has_reflectance", !r.mesh.reflectance.empty()}};
  j["seconds"] = {{"scans", r.scan_seconds},
                  {"registration", r.registration.seconds},
                  {"surface", s.seconds},
                  {"total", r.seconds}};
  return j;
}

Status WriteReconstruction(const std::string& out_dir, const std::vector<std::string>& files,
                           const ReconstructResult& result) {
  ER_RETURN_IF_ERROR(MakeDirs(out_dir));
  ER_RETURN_IF_ERROR(WriteFileAtomic(out_dir + "/registration.json",
                                     RegistrationJson(files, result.registration).dump(2) + "\n"));
  return WriteMeshPly(out_dir + "/mesh.ply", result.mesh);
}

}  // namespace er
