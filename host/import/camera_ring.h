#pragma once
// Table angles for imported views that carry none: the camera centres of a turntable capture
// lie on a ring about the table's axis, so each view's angle is its camera's azimuth about the
// ring's fitted axis.
#include <vector>

#include "common/geometry.h"

namespace er {

// The ring the cameras lie on: its axis (normal of the best plane through the camera centres)
// and centre. The axis sign is chosen so the table angles grow with the views' order.
struct CameraRing {
  Vec3 centre = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
  Vec3 x = Vec3::UnitX();  // towards the first camera
};

struct RingAngles {
  CameraRing ring;
  std::vector<double> angle_deg;  // one per centre, [0, 360), the first 0
};

// The rig's convention turns the object by +a, which moves the camera by -a about the axis, so
// a = -(azimuth - first azimuth). Fewer than 3 centres give angle 0 for every view.
RingAngles TableAnglesFromRing(const std::vector<Vec3>& centres);

}  // namespace er
