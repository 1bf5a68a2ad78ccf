// The real line-laser driver on the simulated rig: the sim camera renders the two sim lasers'
// stripes (hal/sim/laser_sheet.h) through a distorted true lens; the scanner is given that lens
// and the true laser planes as its calibration. Every profile point is held against the truth:
// the surface (mesh or table top) the camera sees along the point's own pixel ray, and whether
// the laser's origin sees it.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/raycast/ray_caster.h"
#include "hal/drivers/line_laser_scanner.h"
#include "hal/rig_devices.h"
#include "hal/sim/scene.h"
#include "hal/sim/sim_calibration.h"
#include "hal/sim/sim_world.h"
#include "tests/hal/sim_rig_config.h"

namespace er::hal {
namespace {

// sim.json with the line-laser backend, a distorted lens off centre, and a calibration that is
// the truth (lens, camera pose, laser planes).
RigConfig TrueLineLaserRig() {
  RigConfig c = test::PerfectMechanicsConfig();
  c.range_scanner.backend = "line-laser";
  c.sim.true_cam_from_table.reset();
  Intrinsics k = c.calibration.camera;
  k.k1 = -0.1;
  k.k2 = 0.02;
  k.cx += 7.5;
  k.cy -= 5.25;
  c.calibration.camera = k;
  c.sim.true_camera = k;
  c.sim.camera_noise_sigma = 0.8;
  c.sim.supersample = 3;
  const Pose3 cam_from_table = sim::TrueCamFromTable(c);
  c.calibration.lasers.clear();
  for (const SimConfig::Laser& l : c.sim.lasers) {
    sim::SceneLaser s;
    EXPECT_TRUE(sim::SceneLaserOf(c, l.line, s));
    const Vec3 n = cam_from_table.linear() * s.normal_table;
    const double d = s.d - n.dot(cam_from_table.translation());
    c.calibration.lasers.push_back({l.line, {n.x(), n.y(), n.z(), d}});
  }
  return c;
}

// What the camera sees along a unit ray (world frame): the mesh or the table top.
struct Truth {
  const TriMesh& mesh;
  const RayCaster& caster;
  double table_radius;
  // Distance along the ray to the first surface; infinity when none.
  double Hit(const Eigen::Vector3f& org, const Eigen::Vector3f& dir) const {
    const RayHit h = caster.Intersect(org, dir, 0, std::numeric_limits<float>::infinity());
    double t = h.hit ? h.t : std::numeric_limits<double>::infinity();
    if (dir.z() < 0) {
      const double tt = -org.z() / dir.z();
      const Eigen::Vector3f p = org + static_cast<float>(tt) * dir;
      if (p.head<2>().norm() <= table_radius && tt < t) t = tt;
    }
    return t;
  }
};

struct LaserStats {
  std::vector<double> errors_m;  // along the pixel ray: |triangulated - true surface|
  int points = 0;
  int shadowed = 0;              // points whose true surface the laser's origin cannot see
  int shadow_crossings = 0;      // where the plane meets surface the camera sees, in the laser's shadow
  int shadow_crossings_with_point = 0;  // ... with the row's profile point within 2 px
};

class LineLaserSimTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = TrueLineLaserRig();
    Status s = sim::SimWorld::Create(config_, clock_, world_);
    if (s.code() == Code::kUnsupported) GTEST_SKIP() << "built without the renderer";
    ASSERT_TRUE(s.ok()) << s.ToString();
    s = OpenRigDevices(world_, devices_);
    ASSERT_TRUE(s.ok()) << s.ToString();
    ASSERT_TRUE(RayCaster::Create(world_->scene->Mesh(), caster_).ok());
    ASSERT_TRUE(devices_.turntable->Enable(true).ok());
  }

  // Per image row, the columns where the laser's plane crosses surface the camera sees that lies
  // in the laser's shadow (a crossing between two neighbouring pixels of one surface, checked
  // toward the origin).
  // `shadowed` false: the lit crossings instead. Columns in image coordinates (pixel i spans
  // [i, i + 1)).
  std::vector<std::vector<double>> ShadowCrossings(const Truth& truth, const Pose3& world_from_cam,
                               const Eigen::Vector3f& source, const Eigen::Vector3f& normal,
                               float d, bool shadowed = true) const {
    const Intrinsics& k = *config_.sim.true_camera;
    const Eigen::Vector3f org = world_from_cam.translation().cast<float>();
    std::vector<std::vector<double>> rows(k.height);
    for (int v = 0; v < k.height; ++v) {
      double prev_t = 0, prev_s = 0;
      Eigen::Vector3f prev_p;
      for (int u = 0; u < k.width; ++u) {
        const Eigen::Vector3f dir =
            (world_from_cam.linear() * k.Unproject(u + 0.5, v + 0.5)).normalized().cast<float>();
        const double t = truth.Hit(org, dir);
        if (!std::isfinite(t)) {
          prev_t = 0;
          continue;
        }
        const Eigen::Vector3f p = org + static_cast<float>(t) * dir;
        const double sd = normal.dot(p) + d;
        if (prev_t > 0 && (sd > 0) != (prev_s > 0) && std::fabs(t - prev_t) < 0.003) {
          const Eigen::Vector3f c = prev_p + static_cast<float>(prev_s / (prev_s - sd)) * (p - prev_p);
          const Eigen::Vector3f to = source - c;
          // A cast shadow: the occluder lies more than 2 mm from the crossing. Nearer is the
          // terminator, where the sheet grazes the surface and renderer and test may round
          // either way.
          const bool occluded =
              caster_->Occluded(c + 2e-3f * to.normalized(), to.normalized(), 0, to.norm() - 2e-3f);
          if (occluded == shadowed) rows[v].push_back(u - 0.5 + prev_s / (prev_s - sd));
        }
        prev_t = t, prev_s = sd, prev_p = p;
      }
    }
    return rows;
  }

  // Scans at `angle_deg` and scores each laser's profile against the truth.
  void ScanAt(double angle_deg, std::map<std::string, LaserStats>& stats) {
    Status moved = devices_.turntable->MoveTo(angle_deg);
    ASSERT_TRUE(moved.ok()) << moved.ToString();
    Nanos settled = 0;
    ASSERT_TRUE(devices_.turntable->WaitSettled(settled).ok());
    std::vector<RangeCapture> caps;
    Status s = devices_.range_scanner->Scan(caps);
    ASSERT_TRUE(s.ok()) << s.ToString();
    ASSERT_EQ(caps.size(), 2u);
    const double true_angle = world_->table.TrueAngleAt(clock_.Now());
    const Pose3 cam_from_table = sim::TrueCamFromTable(config_);
    const Pose3 world_from_cam = (cam_from_table * TableFromWorld(true_angle)).inverse();
    const Pose3 cam_from_scanner =
        cam_from_table * config_.calibration.scanner_from_table.inverse();
    const Truth truth{world_->scene->Mesh(), *caster_, config_.sim.table.radius_m};
    const Eigen::Vector3f org = world_from_cam.translation().cast<float>();
    for (const RangeCapture& cap : caps) {
      sim::SceneLaser laser;
      ASSERT_TRUE(sim::SceneLaserOf(config_, cap.laser, laser));
      const Eigen::Vector3f source =
          (TableFromWorld(true_angle).inverse() * laser.origin_table).cast<float>();
      LaserStats& st = stats[cap.laser];
      const Pose3 world_from_table = TableFromWorld(true_angle).inverse();
      const Eigen::Vector3f normal = (world_from_table.linear() * laser.normal_table).cast<float>();
      const std::vector<std::vector<double>> shadow =
          ShadowCrossings(truth, world_from_cam, source, normal, -normal.dot(source));
      const std::vector<std::vector<double>> lit =
          ShadowCrossings(truth, world_from_cam, source, normal, -normal.dot(source), false);
      const Intrinsics& k = *config_.sim.true_camera;
      for (std::size_t v = 0; v < shadow.size(); ++v) {
        st.shadow_crossings += static_cast<int>(shadow[v].size());
        if (!cap.scan.valid[v]) continue;
        const double u = k.Project(cam_from_scanner * cap.scan.points[v].cast<double>()).x();
        // A point within 2 px of a lit crossing of the same row is that crossing's (a shadow's
        // edge), not a stripe drawn into the shadow.
        bool near_lit = false;
        for (double lu : lit[v]) near_lit |= std::fabs(lu - u) < 2.0;
        if (near_lit) continue;
        for (double su : shadow[v])
          if (std::fabs(su - u) < 2.0) ++st.shadow_crossings_with_point;
      }
      for (std::size_t i = 0; i < cap.scan.points.size(); ++i) {
        if (!cap.scan.valid[i]) continue;
        const Vec3 p_cam = cam_from_scanner * cap.scan.points[i].cast<double>();
        const Eigen::Vector3f dir = (world_from_cam.linear() * p_cam.normalized()).cast<float>();
        const double t = truth.Hit(org, dir);
        ++st.points;
        if (!std::isfinite(t)) {
          st.errors_m.push_back(1.0);  // a point where the camera sees nothing
          continue;
        }
        st.errors_m.push_back(std::fabs(p_cam.norm() - t));
        const Eigen::Vector3f p = org + static_cast<float>(t) * dir;
        const Eigen::Vector3f to = source - p;
        const Eigen::Vector3f start = p + 1e-4f * to.normalized();
        if (caster_->Occluded(start, to.normalized(), 0, to.norm())) ++st.shadowed;
      }
    }
  }

  RigConfig config_;
  VirtualClock clock_;
  std::shared_ptr<sim::SimWorld> world_;
  RigDevices devices_;
  std::unique_ptr<RayCaster> caster_;
};

// The laser-on minus laser-off frame's largest difference (0-255) within a pixel of each
// crossing, over all crossings.
std::vector<int> DifferenceAt(const CameraFrame& on, const CameraFrame& off,
                              const std::vector<std::vector<double>>& crossings) {
  std::vector<int> out;
  for (std::size_t v = 0; v < crossings.size(); ++v)
    for (double u : crossings[v]) {
      int best = 0;
      for (int i = static_cast<int>(u) - 1; i <= static_cast<int>(u) + 1; ++i) {
        if (i < 0 || i >= on.width) continue;
        const std::size_t px = (v * on.width + i) * 3;
        best = std::max(best, int(on.data[px]) - int(off.data[px]));
      }
      out.push_back(best);
    }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 1.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST_F(LineLaserSimTest, ProfilesLieOnTheTrueSurfaceForBothLasers) {
  std::map<std::string, LaserStats> stats;
  for (double a : {0.0, 75.0, 190.0, 280.0}) {
    ScanAt(a, stats);
    if (HasFatalFailure()) return;
  }
  ASSERT_EQ(stats.size(), 2u);
  for (const auto& [line, st] : stats) {
    std::vector<double> sorted = st.errors_m;
    std::sort(sorted.begin(), sorted.end());
    const double median = Median(st.errors_m);
    const double p90 = sorted.empty() ? 1.0 : sorted[sorted.size() * 9 / 10];
    std::printf("%s: %d points at 4 stops, |error| median %.3f mm, 90%% %.3f mm, max %.1f mm; "
                "%d in the laser's shadow; %d stripe crossings in shadow, %d of them with a point\n",
                line.c_str(), st.points, 1e3 * median, 1e3 * p90,
                sorted.empty() ? 0.0 : 1e3 * sorted.back(), st.shadowed, st.shadow_crossings,
                st.shadow_crossings_with_point);
    // 480 image rows a stop; the stripe crosses the object and the table on most of them.
    EXPECT_GT(st.points, 4 * 300) << line;
    EXPECT_LT(median, 0.0002) << line;
    EXPECT_LT(p90, 0.001) << line;
    // A point lit where the laser cannot reach would be a stripe drawn through the object.
    EXPECT_LE(st.shadowed, st.points / 200) << line;
    // The object casts the laser's shadow on itself and the table: where the plane crosses
    // shadowed surface, the profile has no point that no lit crossing explains.
    EXPECT_GE(st.shadow_crossings, 20) << line;
    EXPECT_LE(st.shadow_crossings_with_point, st.shadow_crossings / 10) << line;
  }
}

TEST_F(LineLaserSimTest, TheStripeIsDarkInTheLasersShadowAndBrightWhereItIsLit) {
  ASSERT_TRUE(devices_.turntable->MoveTo(75.0).ok());
  Nanos settled = 0;
  ASSERT_TRUE(devices_.turntable->WaitSettled(settled).ok());
  Camera& cam = *devices_.camera;
  CameraSettings cs;
  cs.width = config_.camera.width;
  cs.height = config_.camera.height;
  ASSERT_TRUE(cam.Configure(cs).ok());
  ASSERT_TRUE(cam.Start().ok());
  const double true_angle = world_->table.TrueAngleAt(clock_.Now());
  const Pose3 world_from_table = TableFromWorld(true_angle).inverse();
  const Pose3 world_from_cam = world_from_table * sim::TrueCamFromTable(config_).inverse();
  const Truth truth{world_->scene->Mesh(), *caster_, config_.sim.table.radius_m};
  CameraFrame off;
  ASSERT_TRUE(cam.Capture(off, Ms(1000)).ok());
  long shadowed = 0, shadowed_bright = 0;
  for (const SimConfig::Laser& l : config_.sim.lasers) {
    std::unique_ptr<DigitalOutput> line;
    ASSERT_TRUE(world_->OpenOutput(l.line, line).ok());
    ASSERT_TRUE(line->Set(true).ok());
    CameraFrame on;
    ASSERT_TRUE(cam.Capture(on, Ms(1000)).ok());
    ASSERT_TRUE(line->Set(false).ok());
    sim::SceneLaser laser;
    ASSERT_TRUE(sim::SceneLaserOf(config_, l.line, laser));
    const Eigen::Vector3f source = (world_from_table * laser.origin_table).cast<float>();
    const Eigen::Vector3f normal = (world_from_table.linear() * laser.normal_table).cast<float>();
    const std::vector<int> dark = DifferenceAt(
        on, off, ShadowCrossings(truth, world_from_cam, source, normal, -normal.dot(source), true));
    const std::vector<int> lit = DifferenceAt(
        on, off, ShadowCrossings(truth, world_from_cam, source, normal, -normal.dot(source), false));
    const auto over = [&](const std::vector<int>& v) {
      return std::count_if(v.begin(), v.end(), [&](int d) { return d >= config_.range_scanner.peak_threshold; });
    };
    std::printf("%s: %zu lit crossings, %ld over the peak threshold; %zu in shadow, %ld over it\n",
                l.line.c_str(), lit.size(), over(lit), dark.size(), over(dark));
    EXPECT_GT(lit.size(), 300u) << l.line;
    EXPECT_GT(over(lit), static_cast<long>(lit.size() * 9 / 10)) << l.line;
    shadowed += static_cast<int>(dark.size());
    shadowed_bright += over(dark);
  }
  EXPECT_GE(shadowed, 10) << "the object casts no laser shadow the camera sees";
  // A shadow's edge may fall within the pixel either side of a crossing: allow one in ten.
  EXPECT_LE(shadowed_bright, shadowed / 10);
  EXPECT_TRUE(cam.Stop().ok());
}

}  // namespace
}  // namespace er::hal
