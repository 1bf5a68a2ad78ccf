#pragma once
// A colour frame's camera as the warps use it (warp_triangle.cpp, warp_chart.cpp): where a
// surface point lands in the image and whether the camera sees it.
#include <Eigen/Core>

#include "common/raycast/ray_caster.h"
#include "host/cells/cell_frames.h"

namespace er {

struct FrameView {
  Eigen::Matrix3f R;
  Eigen::Vector3f t, C;  // cam_from_world's translation; the camera centre in the world
  Intrinsics K;
  float W, H;

  explicit FrameView(const CellFrame& f)
      : R(f.cam_from_world.linear().cast<float>()),
        t(f.cam_from_world.translation().cast<float>()),
        C(f.cam_from_world.inverse().translation().cast<float>()),
        K(f.intrinsics),
        W(static_cast<float>(f.intrinsics.width)),
        H(static_cast<float>(f.intrinsics.height)) {}

  // Pixel position of P; false when P is not in front of the camera.
  bool Project(const Eigen::Vector3f& P, float& x, float& y) const {
    const Eigen::Vector3f pc = R * P + t;
    if (pc.z() <= 1e-6f) return false;
    const Eigen::Vector2f px = K.ProjectT<float>(pc);
    x = px.x();
    y = px.y();
    return true;
  }
  // P projects into the image and the ray from the camera centre meets nothing before it (an
  // Embree occlusion ray stopping 1e-4 of the distance short).
  bool Sees(const RayCaster& caster, const Eigen::Vector3f& P, float& x, float& y) const {
    if (!Project(P, x, y) || x < 0 || y < 0 || x > W || y > H) return false;
    Eigen::Vector3f d = P - C;
    const float dist = d.norm();
    d /= dist;
    return !caster.Occluded(C, d, 0.0f, dist * (1.0f - 1e-4f));
  }
};

}  // namespace er
