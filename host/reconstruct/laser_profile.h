#pragma once
// One line-laser profile: the stripe one laser draws on the object at one table stop, as the
// camera sees it, triangulated against that laser's calibrated light plane. A stripe detector
// gives at most one sub-pixel point per image row, so a profile is a thin curve of points.
#include <vector>

#include <Eigen/Core>

namespace er {

struct LaserProfile {
  double angle_deg = 0.0;                   // the table's measured angle at the stop (the tag's)
  int laser = 0;                            // which laser drew the stripe (0, 1, ...)
  std::vector<Eigen::Vector3d> points_cam;  // camera frame, metres
  std::vector<float> intensity;             // per point, the stripe's brightness 0..1 (a
                                            // reflectance proxy); empty: unknown
};

}  // namespace er
