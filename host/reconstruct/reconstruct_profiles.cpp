// The reconstruct stage on line-laser profiles: one cloud placed by the calibration, then the
// surface path every range pass shares (surface.h).
#include <algorithm>
#include <chrono>

#include "common/log.h"
#include "host/reconstruct/omp_limit.h"
#include "host/reconstruct/reconstruct.h"

namespace er {

SurfaceOptions LineLaserSurfaceOptions(SurfaceOptions s) {
  s.component_share = std::max(s.component_share, 0.01);
  s.trim_distance = 0.0;
  s.floor = Eigen::Vector4d(0.0, 0.0, 1.0, 0.0);
  return s;
}

ReconstructResult ReconstructProfiles(const std::vector<LaserProfile>& profiles,
                                      const Pose3& cam_from_table, const ReconstructOptions& o) {
  ThrowIfError(o.Check());
  if (profiles.empty()) throw Error("no profiles to reconstruct from");
  const auto t0 = std::chrono::steady_clock::now();
  auto log = Log("reconstruct");
  const OmpThreadLimit omp_limit(o.deterministic ? 1 : 0);
  const ProfileCloud pc = MakeProfileCloud(profiles, cam_from_table, o.profile);
  log->info("{} profiles: {} points, {} kept ({} table, {} outliers, {} grazing)",
            profiles.size(), pc.profile_points, pc.cloud.points.size(), pc.dropped_table,
            pc.dropped_outliers, pc.dropped_grazing);
  ReconstructResult out;
  out.laser_agreement = MeasureLaserAgreement(profiles, cam_from_table, o.agreement);
  for (const LaserPairAgreement& a : out.laser_agreement) {
    if (a.points == 0) {
      log->warn("lasers {} and {}: no surface both light, their agreement is not measured", a.laser_a, a.laser_b);
      continue;
    }
    log->info("lasers {} and {} agree: median {:.3f} mm, p95 {:.3f} mm over {} points", a.laser_a, a.laser_b,
              a.median * 1e3, a.p95 * 1e3, a.points);
    if (a.median > o.agreement_warn)
      log->warn("lasers {} and {} lie {:.2f} mm apart (median) where both light the surface: the calibration "
                "(its laser planes or cam_from_table) is off; run etex calibrate on a calibration pass",
                a.laser_a, a.laser_b, a.median * 1e3);
  }
  out.scan_points = {pc.cloud.points.size()};
  out.scan_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  SurfaceOptions surface = LineLaserSurfaceOptions(o.surface);
  if (o.deterministic) surface.threads = 1;
  out.mesh = BuildSurface({pc.cloud}, {Pose3::Identity()}, surface, &out.surface);
  log->info("surface: {} triangles, {:.2f} s", out.mesh.faces.size(), out.surface.seconds);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace er
