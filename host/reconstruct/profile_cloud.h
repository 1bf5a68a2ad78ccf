#pragma once
// Line-laser profiles -> one oriented point cloud in the world (object) frame:
//   p_world = TableFromWorld(angle)^-1 * cam_from_table^-1 * p_cam
// Every laser's profiles are merged as they are, with no registration between them: the
// calibration (cam_from_table, the laser planes the points were triangulated with) must make
// them agree. Then outliers go (statistical and radius tests), points on or below the table top
// go, normals come from 3-D neighbourhoods and face the camera that saw each point.
#include <vector>

#include "common/geometry.h"
#include "common/status.h"
#include "host/reconstruct/laser_profile.h"
#include "host/reconstruct/scan_cloud.h"

namespace er {

struct ProfileCloudOptions {
  // Points whose height above the table top (table frame z) is at most this are the table, or
  // the stripe where it meets the object (metres).
  double table_margin = 0.0005;
  // Statistical outlier removal: neighbours per point and the std-dev ratio (0 = off).
  int outlier_neighbours = 20;
  double outlier_std_ratio = 2.5;
  // Radius outlier removal: a point needs radius_min_points others within outlier_radius
  // (metres; 0 points = off). Profiles are about a row apart along a stripe and a stop apart
  // across, so a real surface point has neighbours on its own and the next profiles.
  int radius_min_points = 4;
  double outlier_radius = 0.003;
  // Normals: Open3D's hybrid search, at most normal_max_nn neighbours within normal_radius
  // (metres). The radius must span a few profiles (a stop is 1.3 mm apart at 8 cm from the
  // axis at 0.9 degrees) yet stay below the object's thinnest part.
  double normal_radius = 0.004;
  int normal_max_nn = 40;
  // After facing each normal to its camera, propagate one orientation over a k-nearest
  // neighbour tree (Open3D's OrientNormalsConsistentTangentPlane, an MST), then flip it back
  // wholesale if most normals then face away from their camera. 0 = off.
  int propagate_neighbours = 0;
  // Points whose normal makes more than this angle with the ray to the camera are dropped
  // (degrees): grazing stripes are the noisiest.
  double max_grazing_deg = 85.0;

  Status Check() const;
};

struct ProfileCloud {
  ScanCloud cloud;                         // world frame; normals face the cameras
  std::vector<Eigen::Vector3d> viewpoints; // per point: the camera centre at its stop (world)
  // What was dropped, for reports.
  std::size_t profile_points = 0;
  std::size_t dropped_table = 0;
  std::size_t dropped_outliers = 0;
  std::size_t dropped_grazing = 0;
};

// Throws er::Error on bad options or when nothing is left.
ProfileCloud MakeProfileCloud(const std::vector<LaserProfile>& profiles,
                              const Pose3& cam_from_table, const ProfileCloudOptions& options);

}  // namespace er
