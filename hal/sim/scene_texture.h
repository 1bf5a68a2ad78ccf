#pragma once
// What colour the surface is at a point. The camera's shading and the scanner's reflectance
// both read it, so the laser's reflectance follows the same painted texture the camera sees.
#include <Eigen/Core>

namespace er::hal::sim {

class SurfaceTexture {
 public:
  virtual ~SurfaceTexture() = default;
  // Linear RGB albedo (0..1) at a surface point: triangle `face`, barycentrics (b1, b2) of its
  // second and third vertex, and the point itself in the world (object) frame.
  virtual Eigen::Vector3f AlbedoAt(int face, float b1, float b2, const Eigen::Vector3f& p) const = 0;
};

// Rec. 709 luminance of linear RGB: the laser's reflectance of a surface of that albedo.
inline float Luminance(const Eigen::Vector3f& rgb) {
  return 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z();
}

}  // namespace er::hal::sim
