#pragma once
// Poses are rigid transforms named by their frames: cam_from_world maps a point given in world
// coordinates into camera coordinates (p_cam = cam_from_world * p_world). Frames of the rig:
//   world  - the object's frame, fixed to the turntable top (it turns with the object);
//   table  - the fixed frame of the turntable base: z along the rotation axis, origin on it;
//   cam    - the colour camera: x right, y down, z forward (OpenCV convention);
//   scanner- the range scanner, same convention as a camera.
// At table angle a (degrees, counter-clockwise about +z seen from above) the object has turned:
//   table_from_world(a) = Rz(a).
#include <array>
#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "common/camera_model.h"
#include "common/status.h"

namespace er {

using Pose3 = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

// table_from_world at a table angle in degrees.
Pose3 TableFromWorld(double angle_deg);

// JSON forms: a pose is a 4x4 row-major array of 16 numbers; intrinsics an object whose
// "distortion" is [k1, k2, p1, p2, k3] (absent: no distortion).
nlohmann::json PoseToJson(const Pose3& pose);
Status PoseFromJson(const nlohmann::json& j, Pose3& out, const std::string& path);
nlohmann::json IntrinsicsToJson(const Intrinsics& k);
Status IntrinsicsFromJson(const nlohmann::json& j, Intrinsics& out, const std::string& path);

// A pose from a rotation vector (axis * angle, radians) and a translation.
Pose3 PoseFromRotVec(const Vec3& rotvec, const Vec3& t);
// A camera at `eye` looking at `target` with `up` roughly up in the image: returns cam_from_X.
Pose3 LookAt(const Vec3& eye, const Vec3& target, const Vec3& up);

}  // namespace er
