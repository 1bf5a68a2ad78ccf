#include "host/import/camera_ring.h"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace er {
namespace {

constexpr double kPi = 3.14159265358979323846;

CameraRing FitRing(const std::vector<Vec3>& centres) {
  CameraRing ring;
  ring.centre = Vec3::Zero();
  for (const Vec3& c : centres) ring.centre += c;
  ring.centre /= static_cast<double>(centres.size());
  Mat3 cov = Mat3::Zero();
  for (const Vec3& c : centres) cov += (c - ring.centre) * (c - ring.centre).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
  ring.axis = eig.eigenvectors().col(0);  // smallest spread: the plane's normal
  const Vec3 d0 = centres[0] - ring.centre;
  ring.x = (d0 - d0.dot(ring.axis) * ring.axis).normalized();
  return ring;
}

// Azimuth of a camera centre about the ring's axis, degrees, counter-clockwise about the axis.
double Azimuth(const CameraRing& ring, const Vec3& c) {
  const Vec3 y = ring.axis.cross(ring.x);
  const Vec3 d = c - ring.centre;
  return std::atan2(d.dot(y), d.dot(ring.x)) * 180.0 / kPi;
}

double Wrap360(double a) {
  a = std::fmod(a, 360.0);
  return a < 0 ? a + 360.0 : a;
}

}  // namespace

RingAngles TableAnglesFromRing(const std::vector<Vec3>& centres) {
  RingAngles r;
  r.angle_deg.assign(centres.size(), 0.0);
  if (centres.empty()) return r;
  r.ring = FitRing(centres);
  if (centres.size() < 3) return r;
  auto angles_for = [&](const CameraRing& ring) {
    std::vector<double> a(centres.size());
    const double a0 = Azimuth(ring, centres[0]);
    for (std::size_t i = 0; i < centres.size(); ++i) a[i] = Wrap360(a0 - Azimuth(ring, centres[i])) + 0.0;
    return a;
  };
  r.angle_deg = angles_for(r.ring);
  if (r.angle_deg[1] > 180.0) {
    r.ring.axis = -r.ring.axis;
    r.angle_deg = angles_for(r.ring);
  }
  return r;
}

}  // namespace er
