#include "hal/sim/default_object.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "hal/sim/scene_polygonise.h"

namespace er::hal::sim {
namespace {

using V3 = Eigen::Vector3f;

// Inigo Quilez's bound for an ellipsoid: close to the true distance near the surface.
float Ellipsoid(const V3& q, const V3& r) {
  const float k0 = q.cwiseQuotient(r).norm();
  const float k1 = q.cwiseQuotient(r.cwiseProduct(r)).norm();
  if (k1 <= 0) return -r.minCoeff();
  return k0 * (k0 - 1.0f) / k1;
}

float Capsule(const V3& p, const V3& a, const V3& b, float r) {
  const V3 pa = p - a, ba = b - a;
  const float t = std::clamp(pa.dot(ba) / ba.squaredNorm(), 0.0f, 1.0f);
  return (pa - t * ba).norm() - r;
}

// A torus about the local z axis.
float Torus(const V3& q, float major, float minor) {
  const float ring = std::hypot(q.x(), q.y()) - major;
  return std::hypot(ring, q.z()) - minor;
}

// Polynomial smooth minimum: blends two shapes over a band of width k.
float SmoothUnion(float a, float b, float k) {
  const float h = std::max(k - std::fabs(a - b), 0.0f) / k;
  return std::min(a, b) - h * h * k * 0.25f;
}

Eigen::Matrix3f RotX(float deg) { return Eigen::AngleAxisf(deg * float(M_PI) / 180, V3::UnitX()).toRotationMatrix(); }
Eigen::Matrix3f RotY(float deg) { return Eigen::AngleAxisf(deg * float(M_PI) / 180, V3::UnitY()).toRotationMatrix(); }

}  // namespace

// Facing -y (towards the camera at table angle 0), sitting on its haunches.
float DefaultObjectField(const V3& p) {
  static const Eigen::Matrix3f kTorsoTilt = RotX(-14).transpose();
  static const Eigen::Matrix3f kEarL = RotY(-18).transpose();
  static const Eigen::Matrix3f kEarR = RotY(18).transpose();
  static const Eigen::Matrix3f kTail = RotY(90).transpose();  // ring in the y-z plane

  float d = Ellipsoid(p - V3(0, 0.02f, 0.04f), V3(0.055f, 0.058f, 0.05f));              // haunches
  d = SmoothUnion(d, Ellipsoid(kTorsoTilt * (p - V3(0, -0.008f, 0.095f)), V3(0.04f, 0.037f, 0.06f)), 0.02f);
  d = SmoothUnion(d, Ellipsoid(p - V3(0, -0.028f, 0.152f), V3(0.036f, 0.032f, 0.03f)), 0.02f);  // head
  d = SmoothUnion(d, Ellipsoid(p - V3(0, -0.055f, 0.143f), V3(0.017f, 0.012f, 0.012f)), 0.01f); // muzzle
  d = SmoothUnion(d, Ellipsoid(kEarL * (p - V3(0.021f, -0.024f, 0.177f)), V3(0.011f, 0.006f, 0.019f)), 0.006f);
  d = SmoothUnion(d, Ellipsoid(kEarR * (p - V3(-0.021f, -0.024f, 0.177f)), V3(0.011f, 0.006f, 0.019f)), 0.006f);
  for (float s : {-1.0f, 1.0f}) {
    d = SmoothUnion(d, Capsule(p, V3(s * 0.017f, -0.036f, 0.008f), V3(s * 0.016f, -0.028f, 0.088f), 0.0105f), 0.01f);
    d = SmoothUnion(d, Ellipsoid(p - V3(s * 0.018f, -0.047f, 0.008f), V3(0.013f, 0.017f, 0.009f)), 0.008f);
    d = SmoothUnion(d, Ellipsoid(p - V3(s * 0.042f, -0.012f, 0.009f), V3(0.013f, 0.024f, 0.01f)), 0.01f);
  }
  // The tail: a ring that leaves the haunches low at the back and rejoins them higher up, so
  // the surface has a handle one can see through from the side.
  d = SmoothUnion(d, Torus(kTail * (p - V3(0.03f, 0.078f, 0.058f)), 0.034f, 0.0075f), 0.006f);
  return std::max(d, -p.z());  // a flat base on the table top
}

TriMesh MakeDefaultObjectMesh(float cell) {
  PolygoniseOptions opt;
  opt.cell = cell;
  opt.min_corner = V3(-0.08f, -0.09f, -0.01f);
  opt.max_corner = V3(0.08f, 0.13f, 0.21f);
  TriMesh mesh = Polygonise(DefaultObjectField, opt);
  mesh.colours.resize(mesh.vertices.size());
  mesh.reflectance.resize(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    mesh.colours[i] = DefaultObjectAlbedo(mesh.vertices[i]);
    mesh.reflectance[i] = Luminance(mesh.colours[i]);
  }
  return mesh;
}

}  // namespace er::hal::sim
