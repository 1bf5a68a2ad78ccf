#pragma once
// Line-laser profiles of a known mesh without a stripe renderer: test data for the line-laser
// reconstruction. Two lasers fixed in the table frame, each a point source whose light plane
// holds the table axis, a few tens of degrees either side of the camera's view plane. At each
// stop the object (world frame) is turned by TableFromWorld(angle); for every image row the
// camera's rays are cast at one-pixel steps, the stripe is where the hit point crosses the
// laser plane (bisected to a thousandth of a pixel), kept when the laser's origin sees it.
// Noise is added along the row, and the noisy pixel is triangulated against the plane, as a
// rig's stripe detector would do. Points are in the camera frame; intensity is the surface's
// reflectance where the stripe falls.
#include <algorithm>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "common/camera_model.h"
#include "common/geometry.h"
#include "common/mesh.h"
#include "common/raycast/ray_caster.h"
#include "host/reconstruct/laser_profile.h"

namespace er::test {

struct LineLaser {
  Vec3 origin_table;            // the point source
  Eigen::Vector4d plane_table;  // n.x + d = 0, unit n (d = 0: through the axis)
};

// Lasers at the camera's distance from the axis and its height, turned by +-angle_deg about
// the axis from it; each plane holds the axis and its laser.
inline std::vector<LineLaser> LasersBesideCamera(const Pose3& cam_from_table, double angle_deg) {
  const Vec3 c = cam_from_table.inverse().translation();
  std::vector<LineLaser> out;
  for (double s : {-1.0, 1.0}) {
    LineLaser l;
    l.origin_table = Eigen::AngleAxisd(s * angle_deg * M_PI / 180.0, Vec3::UnitZ()) * c;
    const Vec3 radial(l.origin_table.x(), l.origin_table.y(), 0.0);
    const Vec3 n = Vec3::UnitZ().cross(radial).normalized();
    l.plane_table << n, 0.0;
    out.push_back(l);
  }
  return out;
}

struct ProfileSimOptions {
  int stops = 400;
  double step_deg = 0.9;
  double noise_px = 0.1;   // sigma of the stripe's position along the row
  std::uint64_t seed = 1;
  int threads = 2;
};

namespace detail {

// The stripe in one image row: the crossings of the laser plane by the camera's hits.
inline bool StripeInRow(const RayCaster& rc, const TriMesh& mesh, const Intrinsics& cam,
                        const Pose3& world_from_cam, const Eigen::Vector4d& plane_w,
                        const Vec3& laser_w, double r_max, double z_max, int row, double* u_out,
                        float* intensity) {
  const Vec3 c = world_from_cam.translation();
  const double v = row + 0.5;
  auto hit_at = [&](double u, Vec3* x) {
    const Vec3 dir = (world_from_cam.linear() * cam.Unproject(u, v)).normalized();
    const RayHit h = rc.Intersect(c.cast<float>(), dir.cast<float>(), 0.0f, 10.0f);
    if (!h.hit) return false;
    *x = c + double(h.t) * dir;
    return true;
  };
  auto in_reach = [&](double u) {  // the ray meets the plane inside the object's cylinder
    const Vec3 dir = world_from_cam.linear() * cam.Unproject(u, v);
    const double den = plane_w.head<3>().dot(dir);
    if (std::abs(den) < 1e-12) return false;
    const double t = -(plane_w.head<3>().dot(c) + plane_w(3)) / den;
    const Vec3 p = c + t * dir;
    return t > 0 && p.head<2>().norm() <= r_max && p.z() >= -0.01 && p.z() <= z_max;
  };
  auto side = [&](const Vec3& x) { return plane_w.head<3>().dot(x) + plane_w(3); };
  double best = -1.0;
  Vec3 prev_x = Vec3::Zero();
  bool prev_ok = false;
  for (int i = 0; i < cam.width; ++i) {
    const double u = i + 0.5;
    Vec3 x = Vec3::Zero();
    const bool ok = in_reach(u) && hit_at(u, &x);
    if (ok && prev_ok && (side(x) > 0) != (side(prev_x) > 0) &&
        (x - prev_x).norm() < 0.005) {  // one surface across the step, not a depth jump
      double lo = u - 1.0, hi = u;
      const bool lo_pos = side(prev_x) > 0;
      Vec3 m = x;
      bool fine = true;
      for (int k = 0; k < 12 && fine; ++k) {
        const double mid = 0.5 * (lo + hi);
        if (!hit_at(mid, &m)) {
          fine = false;
          break;
        }
        ((side(m) > 0) == lo_pos ? lo : hi) = mid;
      }
      const double us = 0.5 * (lo + hi);
      if (fine && hit_at(us, &m)) {
        const Vec3 to_laser = laser_w - m;
        const double dist = to_laser.norm();
        const Vec3 dir = to_laser / dist;
        if (!rc.Occluded((m + 1e-5 * dir).cast<float>(), dir.cast<float>(), 0.0f,
                         float(dist - 1e-4))) {
          // The brightest crossing is the stripe a detector keeps: light falling straight on.
          const Vec3 dc = (world_from_cam.linear() * cam.Unproject(us, v)).normalized();
          const RayHit h = rc.Intersect(c.cast<float>(), dc.cast<float>(), 0.0f, 10.0f);
          if (h.hit) {
            const auto& f = mesh.faces[h.face];
            const Eigen::Vector3f n =
                (mesh.vertices[f(1)] - mesh.vertices[f(0)])
                    .cross(mesh.vertices[f(2)] - mesh.vertices[f(0)])
                    .normalized();
            const double lit = std::abs(n.cast<double>().dot(dir));
            if (lit > best) {
              best = lit;
              *u_out = us;
              *intensity = 1.0f;
              if (!mesh.reflectance.empty())
                *intensity = (1 - h.b1 - h.b2) * mesh.reflectance[f(0)] +
                             h.b1 * mesh.reflectance[f(1)] + h.b2 * mesh.reflectance[f(2)];
            }
          }
        }
      }
    }
    prev_ok = ok;
    prev_x = x;
  }
  return best >= 0.0;
}

}  // namespace detail

// mesh in the world frame; `cam` and cam_from_table the camera that sees the stripes (the
// triangulation uses the same, a perfect calibration). Profiles ordered by stop, then laser.
inline std::vector<LaserProfile> SimulateProfiles(const TriMesh& mesh, const RayCaster& rc,
                                                  const Intrinsics& cam,
                                                  const Pose3& cam_from_table,
                                                  const std::vector<LineLaser>& lasers,
                                                  const ProfileSimOptions& o) {
  double r_max = 0.0, z_max = 0.0;
  for (const auto& p : mesh.vertices) {
    r_max = std::max(r_max, double(p.head<2>().norm()));
    z_max = std::max(z_max, double(p.z()));
  }
  r_max += 0.005;
  z_max += 0.005;
  const Pose3 table_from_cam = cam_from_table.inverse();
  std::vector<LaserProfile> out(static_cast<std::size_t>(o.stops) * lasers.size());
  auto work = [&](std::size_t first, std::size_t step) {
    for (std::size_t j = first; j < out.size(); j += step) {
      const int stop = static_cast<int>(j / lasers.size());
      const int li = static_cast<int>(j % lasers.size());
      const LineLaser& l = lasers[li];
      const double angle = stop * o.step_deg;
      const Pose3 world_from_table = TableFromWorld(angle).inverse();
      const Pose3 world_from_cam = world_from_table * table_from_cam;
      Eigen::Vector4d plane_w;
      plane_w.head<3>() = world_from_table.linear() * l.plane_table.head<3>();
      plane_w(3) = l.plane_table(3) - plane_w.head<3>().dot(world_from_table.translation());
      // The plane in the camera frame, for the triangulation.
      const Vec3 n_c = cam_from_table.linear() * l.plane_table.head<3>();
      const double d_c = l.plane_table(3) - n_c.dot(cam_from_table.translation());
      std::mt19937_64 rng(o.seed * 1000003u + j);
      std::normal_distribution<double> noise(0.0, o.noise_px);
      LaserProfile& p = out[j];
      p.angle_deg = angle;
      p.laser = li;
      for (int row = 0; row < cam.height; ++row) {
        double u = 0.0;
        float in = 0.0f;
        if (!detail::StripeInRow(rc, mesh, cam, world_from_cam, plane_w,
                                 world_from_table * l.origin_table, r_max, z_max, row, &u, &in))
          continue;
        if (o.noise_px > 0.0) u += noise(rng);
        const Vec3 ray = cam.Unproject(u, row + 0.5);
        const double den = n_c.dot(ray);
        if (std::abs(den) < 1e-12) continue;
        p.points_cam.push_back(ray * (-d_c / den));
        p.intensity.push_back(in);
      }
    }
  };
  const int n = std::max(1, o.threads);
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(work, t, n);
  work(0, n);
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace er::test

namespace er::test {

// Whether a line-laser rig could see each world point at all: turned onto either half of
// some laser's plane, is the point in sight of both the camera and that laser? (The stripe
// detector's one point per row is not modelled: an upper bound of what profiles can hold.)
inline std::vector<bool> SeenByLineLasers(const std::vector<Eigen::Vector3f>& points,
                                          const RayCaster& rc, const Pose3& cam_from_table,
                                          const std::vector<LineLaser>& lasers) {
  const Vec3 cam_t = cam_from_table.inverse().translation();
  std::vector<bool> out(points.size(), false);
  auto clear = [&](const Vec3& x, const Vec3& to) {
    const Vec3 d = to - x;
    const double len = d.norm();
    const Vec3 u = d / len;
    return !rc.Occluded((x + 2e-5 * u).cast<float>(), u.cast<float>(), 0.0f, float(len - 1e-4));
  };
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 x = points[i].cast<double>();
    if (x.head<2>().norm() < 1e-6) continue;
    const double theta = std::atan2(x.y(), x.x());
    for (const LineLaser& l : lasers) {
      const double psi = std::atan2(l.origin_table.y(), l.origin_table.x());
      for (double half : {0.0, M_PI}) {
        // table_from_world = Rz(a) puts x at azimuth psi + half.
        const double a = psi + half - theta;
        const Eigen::Matrix3d world_from_table(Eigen::AngleAxisd(-a, Vec3::UnitZ()));
        if (clear(x, world_from_table * cam_t) && clear(x, world_from_table * l.origin_table))
          out[i] = true;
      }
    }
  }
  return out;
}

}  // namespace er::test
