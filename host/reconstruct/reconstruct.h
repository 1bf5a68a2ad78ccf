#pragma once
// The reconstruct stage: range scans + table angles -> registered poses and one closed mesh.
// Open3D stays inside host/reconstruct's .cpp files; this header uses only er types and Eigen.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/mesh.h"
#include "common/range_scan.h"
#include "common/status.h"
#include "host/reconstruct/laser_agreement.h"
#include "host/reconstruct/laser_profile.h"
#include "host/reconstruct/profile_cloud.h"
#include "host/reconstruct/register_scans.h"
#include "host/reconstruct/scan_cloud.h"
#include "host/reconstruct/surface.h"

namespace er {

struct ReconstructOptions {
  // Per scan: grid normals, grazing-angle and outlier filters.
  ScanCloudOptions scan;
  // Line-laser profiles: outliers, table, normals (grids use `scan` and `registration`).
  ProfileCloudOptions profile;
  // Line-laser profiles: how far apart the lasers' copies of the surface lie, and above what
  // median distance that is a warning (metres): a calibration that needs redoing.
  LaserAgreementOptions agreement;
  double agreement_warn = 0.0005;
  // Angle prior, pairwise ICP, pose graph.
  RegistrationOptions registration;
  // Poisson, trim, decimation, attributes.
  SurfaceOptions surface;
  // The same scans give the same mesh on every run. Open3D's OpenMP sums (pairwise ICP, pose
  // graph) and Poisson's parallel solver add in timing-dependent order; the last-bit differences
  // moved the demo's mesh between 29 800 and 29 860 triangles. On, those run on one thread (the
  // multi-view ICP's own threads add in a fixed order and keep `threads`).
  bool deterministic = true;

  Status Check() const;
};

struct ReconstructResult {
  RegistrationResult registration;
  TriMesh mesh;
  SurfaceReport surface;
  std::vector<std::size_t> scan_points;  // per scan, points kept after filtering
  double scan_seconds = 0.0;             // per-scan step, all scans
  // Line-laser profiles only: every pair of lasers, where both light the same surface.
  std::vector<LaserPairAgreement> laser_agreement;
  double seconds = 0.0;                  // whole stage (without reading files)
};

// scans and angles_deg are parallel (angle = table angle of each scan, degrees). Throws
// er::Error on bad options or input.
ReconstructResult Reconstruct(const std::vector<RangeScan>& scans,
                              const std::vector<double>& angles_deg,
                              const ReconstructOptions& options);
// The same from scans already turned into clouds (imported point clouds and meshes);
// scan_seconds is what making them took, for the report.
ReconstructResult ReconstructClouds(const std::vector<ScanCloud>& clouds,
                                    const std::vector<double>& angles_deg,
                                    const ReconstructOptions& options, double scan_seconds = 0.0);

// The same from line-laser profiles (profile_cloud.h): one cloud in the world frame, no
// registration (the calibration places every profile), the table top (world z = 0) as the
// surface's floor, options.surface as LineLaserSurfaceOptions gives it.
// registration.world_from_scan stays empty; scan_points holds the cloud's size.
// What the line-laser path changes in the surface options: pieces with >= 1 % of the largest's
// triangles are kept (a part whose joint no profile saw: the sim cat's ring tail), and no
// support trim (a line laser leaves overhangs facing away from camera and lasers unseen; the
// trim's flat caps there stray farther than Poisson's own closure: 0.66 against 0.42 mm mean
// on the sim cat), the table top (world z = 0) as the floor.
SurfaceOptions LineLaserSurfaceOptions(SurfaceOptions surface);
ReconstructResult ReconstructProfiles(const std::vector<LaserProfile>& profiles,
                                      const Pose3& cam_from_table,
                                      const ReconstructOptions& options);

// registration.json: {"scans": [{"file": ..., "world_from_scan": 16 numbers row-major, null for a
// scan left unregistered}]}.
nlohmann::json RegistrationJson(const std::vector<std::string>& files,
                                const RegistrationResult& registration);
// How one scan was registered (reconstruct.json scans[i].registration).
nlohmann::json ScanRegistrationJson(const ScanRegistration& scan);
// The --json report: poses, pair residuals (RMS in metres), mesh figures, timings.
nlohmann::json ReconstructReportJson(const std::vector<std::string>& files,
                                     const ReconstructResult& result);
// Writes out_dir/registration.json and out_dir/mesh.ply (atomically; creates out_dir).
Status WriteReconstruction(const std::string& out_dir, const std::vector<std::string>& files,
                           const ReconstructResult& result);

}  // namespace er
