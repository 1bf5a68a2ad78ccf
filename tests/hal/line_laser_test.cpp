// The line-laser scanner on synthesised stripe images of known objects (a tilted plane, a
// cylinder) seen by a pinhole camera and lit by a known laser plane: the triangulated points
// against the true surfaces. tests/hal/line_laser_sim_test.cpp runs it on the simulated rig.
#include "hal/drivers/line_laser_scanner.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <optional>

#include <gtest/gtest.h>

#include "hal/rig_devices.h"
#include "hal/sim/sim_world.h"
#include "tests/support/small_sim_json.h"

namespace er::hal {
namespace {

constexpr double kSheetSigmaM = 0.002;  // the laser sheet's Gaussian half-thickness (about 1 px)

// A surface: ray -> hit point (camera frame), and the distance of a point to it.
struct Object {
  std::function<std::optional<Vec3>(const Vec3& dir)> hit;
  std::function<double(const Vec3& p)> distance;
};

Object TiltedPlane() {
  const Vec3 m = Vec3(0.25, -0.15, -1.0).normalized();
  const Vec3 p0(0, 0, 0.55);
  const double e = -m.dot(p0);
  return {[=](const Vec3& dir) -> std::optional<Vec3> {
            const double den = m.dot(dir);
            if (std::fabs(den) < 1e-9) return std::nullopt;
            const double t = -e / den;
            if (t <= 0) return std::nullopt;
            return Vec3(t * dir);
          },
          [=](const Vec3& p) { return std::fabs(m.dot(p) + e); }};
}

// A cylinder along the camera's y axis (vertical in the image), radius 8 cm, 0.5 m away.
Object Cylinder() {
  const double r = 0.08, cz = 0.5;
  return {[=](const Vec3& dir) -> std::optional<Vec3> {
            // (t dx)^2 + (t dz - cz)^2 = r^2
            const double a = dir.x() * dir.x() + dir.z() * dir.z();
            const double b = -2 * cz * dir.z();
            const double c = cz * cz - r * r;
            const double disc = b * b - 4 * a * c;
            if (disc < 0) return std::nullopt;
            const double t = (-b - std::sqrt(disc)) / (2 * a);
            if (t <= 0) return std::nullopt;
            return Vec3(t * dir);
          },
          [=](const Vec3& p) { return std::fabs(std::hypot(p.x(), p.z() - cz) - r); }};
}

// The laser plane (n, d) through an emitter at `at`, aimed at `target`, containing `along`.
void PlaneThrough(const Vec3& at, const Vec3& target, const Vec3& along, Vec3& n, double& d) {
  n = (target - at).cross(along).normalized();
  d = -n.dot(at);
}

class FakeLaser final : public DigitalOutput {
 public:
  explicit FakeLaser(Clock& clock) : clock_(clock) {}
  Status Set(bool v) override {
    if (v != on_) switches_.push_back({clock_.Now(), v});
    on_ = v;
    return Status::Ok();
  }
  std::string Name() const override { return "fake-laser"; }
  bool OnAt(Nanos t) const {
    bool on = false;
    for (const auto& [at, v] : switches_)
      if (at <= t) on = v;
    return on;
  }
  bool on() const { return on_; }

 private:
  Clock& clock_;
  bool on_ = false;
  std::vector<std::pair<Nanos, bool>> switches_;
};

// A camera streaming continuously: frame i is exposed from start + i * period and delivered at
// the end of its exposure, showing the laser as it was when the exposure began (so the first
// frame delivered after a switch is stale and must be thrown away).
class StripeCamera final : public Camera {
 public:
  // `split_x`: the albedo edge runs along x = 0 instead of y = 0 (keep it across the stripe).
  StripeCamera(Intrinsics k, Object object, Vec3 n, double d, const FakeLaser& laser, Clock& clock,
               bool split_x)
      : k_(k), object_(std::move(object)), n_(n), d_(d), laser_(laser), clock_(clock),
        split_x_(split_x) {}
  std::string Name() const override { return "stripe-camera"; }
  Status Configure(const CameraSettings&) override { return Status::Ok(); }
  Status Start() override {
    next_ = clock_.Now();
    return Status::Ok();
  }
  Status Stop() override { return Status::Ok(); }
  Status Capture(CameraFrame& out, Nanos) override {
    const Nanos exposure = next_;
    next_ += kPeriod;
    clock_.SleepUntil(std::max(clock_.Now(), exposure + kPeriod));
    out = Render(laser_.OnAt(exposure));
    out.exposure_start_ns = exposure;
    out.sequence = seq_++;
    out.exposure_us = 10000;
    return Status::Ok();
  }
  // Albedo 1 on one side of the optical axis (y < 0, or x < 0), 0.5 on the other.
  static double Side(const Vec3& p, bool split_x) { return split_x ? p.x() : p.y(); }
  double Albedo(const Vec3& p) const { return Side(p, split_x_) < 0 ? 1.0 : 0.5; }
  CameraFrame Render(bool laser_on) const {
    CameraFrame f;
    f.width = k_.width;
    f.height = k_.height;
    f.pixel_format = "RGB24";
    f.data.assign(static_cast<std::size_t>(f.width) * f.height * 3, 0);
    std::uint32_t noise = laser_on ? 777u : 12345u;  // independent noise in the two frames
    constexpr int kSub = 4;
    for (int r = 0; r < f.height; ++r) {
      for (int c = 0; c < f.width; ++c) {
        double stripe = 0, base = 0;
        for (int a = 0; a < kSub; ++a) {
          for (int b = 0; b < kSub; ++b) {
            const Vec3 dir = k_.Unproject(c + (a + 0.5) / kSub, r + (b + 0.5) / kSub);
            const std::optional<Vec3> p = object_.hit(dir);
            if (!p) continue;
            const double dist = n_.dot(*p) + d_;
            base += 40 * Albedo(*p);
            stripe += 200 * Albedo(*p) * std::exp(-dist * dist / (2 * kSheetSigmaM * kSheetSigmaM));
          }
        }
        base /= kSub * kSub;
        stripe /= kSub * kSub;
        noise = noise * 1103515245u + 12345u;
        const double jitter = static_cast<double>((noise >> 16) % 5) - 2.0;  // +-2 grey levels
        const double red = base + (laser_on ? stripe : 0) + jitter;
        const std::size_t i = (static_cast<std::size_t>(r) * f.width + c) * 3;
        f.data[i] = static_cast<std::uint8_t>(std::clamp(red, 0.0, 255.0));
        f.data[i + 1] = static_cast<std::uint8_t>(std::clamp(base + jitter, 0.0, 255.0));
        f.data[i + 2] = static_cast<std::uint8_t>(std::clamp(base, 0.0, 255.0));
      }
    }
    return f;
  }

 private:
  static constexpr Nanos kPeriod = 33 * kNsPerMs;
  Intrinsics k_;
  Object object_;
  Vec3 n_;
  double d_;
  const FakeLaser& laser_;
  Clock& clock_;
  Nanos next_ = 0;
  std::int64_t seq_ = 0;
  bool split_x_ = false;
};

Intrinsics TestCamera() {
  Intrinsics k;
  k.width = 320;
  k.height = 240;
  k.fx = k.fy = 300;
  k.cx = 160;
  k.cy = 120;
  return k;
}

struct Result {
  RangeScan scan;
  bool laser_left_on = true;
  double rms_m = 0, max_m = 0, refl_ratio = 0;
};

// Scans `object` with a laser at `emitter` containing direction `along`; measures every valid
// point's distance to the true surface.
Result ScanObject(const Object& object, const Vec3& emitter, const Vec3& along, bool vertical) {
  VirtualClock clock;
  const Intrinsics k = TestCamera();
  LineLaserOptions o;
  LaserPlane plane;
  plane.line = "fake";
  PlaneThrough(emitter, Vec3(0, 0, 0.5), along, plane.normal_cam, plane.d);
  o.lasers = {plane};
  o.vertical_stripe = vertical;
  o.camera = k;
  auto laser = std::make_unique<FakeLaser>(clock);
  FakeLaser& laser_ref = *laser;
  StripeCamera camera(k, object, plane.normal_cam, plane.d, laser_ref, clock, !vertical);
  std::vector<std::unique_ptr<DigitalOutput>> lasers;
  lasers.push_back(std::move(laser));
  LineLaserScanner scanner(o, camera, std::move(lasers), clock);
  std::vector<RangeCapture> caps;
  Result res;
  Status s = scanner.Scan(caps);
  EXPECT_TRUE(s.ok()) << s.ToString();
  if (caps.size() != 1) {
    ADD_FAILURE() << caps.size() << " captures for one laser";
    return res;
  }
  const RangeCapture& cap = caps.front();
  EXPECT_EQ(cap.laser, "fake");
  res.scan = cap.scan;
  res.laser_left_on = laser_ref.on();
  double sum2 = 0, bright = 0, dark = 0;
  int n = 0, nb = 0, nd = 0;
  for (std::size_t i = 0; i < cap.scan.points.size(); ++i) {
    if (!cap.scan.valid[i]) continue;
    const Vec3 p = cap.scan.points[i].cast<double>();
    const double e = object.distance(p);
    sum2 += e * e;
    res.max_m = std::max(res.max_m, e);
    ++n;
    const double side = StripeCamera::Side(p, !vertical);
    if (std::fabs(side) < 0.01) continue;  // stay clear of the albedo edge
    (side < 0 ? bright : dark) += cap.scan.reflectance[i];
    (side < 0 ? nb : nd) += 1;
  }
  res.rms_m = n ? std::sqrt(sum2 / n) : 1;
  res.refl_ratio = nb && nd ? (bright / nb) / (dark / nd) : 0;
  return res;
}

TEST(LineLaser, PeakIsTheCentreOfAGaussianStripe) {
  for (double centre : {10.0, 10.25, 10.5, 10.8}) {
    std::vector<float> v(21);
    for (int i = 0; i < 21; ++i) v[i] = 3 + 180 * std::exp(-(i - centre) * (i - centre) / (2 * 1.2 * 1.2));
    double pos = 0, peak = 0;
    ASSERT_TRUE(FindStripePeak(v.data(), 21, 1, 20, 3, pos, peak));
    EXPECT_NEAR(pos, centre, 0.03);
    EXPECT_GT(peak, 150);
  }
  std::vector<float> flat(21, 10);
  double pos = 0, peak = 0;
  EXPECT_FALSE(FindStripePeak(flat.data(), 21, 1, 20, 3, pos, peak));
}

// A row where the sheet lights two surfaces (a tail before a body): both stripes, left to right,
// the dimmer one too; a second maximum within 2 * window of a brighter one is the same stripe.
TEST(LineLaser, PeaksFindsTwoStripesInOneRowAndMergesCloseMaxima) {
  auto stripe = [](double c, double a, int i) { return a * std::exp(-(i - c) * (i - c) / (2 * 1.2 * 1.2)); };
  std::vector<float> v(60);
  for (int i = 0; i < 60; ++i) v[i] = static_cast<float>(3 + stripe(40.3, 200, i) + stripe(12.6, 60, i));
  double pos[4], peak[4];
  ASSERT_EQ(FindStripePeaks(v.data(), 60, 1, 20, 3, 2, pos, peak), 2);
  EXPECT_NEAR(pos[0], 12.6, 0.05);
  EXPECT_NEAR(pos[1], 40.3, 0.03);
  EXPECT_GT(peak[1], peak[0]);
  // Only one kept: the brighter.
  ASSERT_EQ(FindStripePeaks(v.data(), 60, 1, 20, 3, 1, pos, peak), 1);
  EXPECT_NEAR(pos[0], 40.3, 0.03);
  // The dimmer one under the threshold: one peak.
  EXPECT_EQ(FindStripePeaks(v.data(), 60, 1, 80, 3, 2, pos, peak), 1);
  // A dip in a stripe's top (noise) is no second stripe.
  std::vector<float> w(30, 3.0f);
  for (int i = 0; i < 30; ++i) w[i] += static_cast<float>(stripe(15.0, 150, i));
  w[15] -= 20;
  EXPECT_EQ(FindStripePeaks(w.data(), 30, 1, 20, 3, 2, pos, peak), 1);
  // A saturated stripe: one peak, at the plateau's middle.
  std::vector<float> s(30, 3.0f);
  for (int i = 10; i <= 16; ++i) s[i] = 255;
  s[9] = s[17] = 120;
  ASSERT_EQ(FindStripePeaks(s.data(), 30, 1, 20, 3, 2, pos, peak), 1);
  EXPECT_NEAR(pos[0], 13.0, 1e-9);
}

TEST(LineLaser, TriangulatesATiltedPlaneWithAVerticalStripe) {
  const Result r = ScanObject(TiltedPlane(), Vec3(0.12, 0, 0), Vec3(0, 1, 0), true);
  EXPECT_GE(r.scan.ValidCount(), 228u) << "one point per image row (240)";
  EXPECT_LT(r.rms_m, 0.0003);
  EXPECT_LT(r.max_m, 0.001);
  EXPECT_NEAR(r.refl_ratio, 2.0, 0.2) << "reflectance follows the surface's albedo";
  EXPECT_FALSE(r.laser_left_on);
}

TEST(LineLaser, TriangulatesATiltedPlaneWithAHorizontalStripe) {
  const Result r = ScanObject(TiltedPlane(), Vec3(0, 0.12, 0), Vec3(1, 0, 0), false);
  EXPECT_GE(r.scan.ValidCount(), 304u) << "one point per image column (320)";
  EXPECT_LT(r.rms_m, 0.0003);
  EXPECT_LT(r.max_m, 0.001);
  EXPECT_NEAR(r.refl_ratio, 2.0, 0.2);
}

TEST(LineLaser, TriangulatesACylinderAndLeavesTheRestInvalid) {
  const Result r = ScanObject(Cylinder(), Vec3(0.12, 0, 0), Vec3(0, 1, 0), true);
  EXPECT_GE(r.scan.ValidCount(), 228u);
  EXPECT_LT(r.rms_m, 0.0003);
  EXPECT_LT(r.max_m, 0.0012);
  EXPECT_EQ(r.scan.rows, 240) << "a profile: one entry per image row and peak";
  EXPECT_EQ(r.scan.cols, LineLaserOptions{}.peaks_per_line);
}

TEST(LineLaser, NoStripeNoPoints) {
  // Nothing where the laser meets the scene: an object entirely on the far side.
  Object none{[](const Vec3&) -> std::optional<Vec3> { return std::nullopt; },
              [](const Vec3&) { return 0.0; }};
  const Result r = ScanObject(none, Vec3(0.12, 0, 0), Vec3(0, 1, 0), true);
  EXPECT_EQ(r.scan.ValidCount(), 0u);
}

nlohmann::json SimConfigJson() {
  nlohmann::json j = test::SmallSimRigJson();
  j["sim"]["supersample"] = 1;
  j["range_scanner"]["backend"] = "line-laser";
  return j;
}

TEST(LineLaser, SelectedByTheRigConfigAndNeedsEachLasersPlane) {
  nlohmann::json j = SimConfigJson();
  nlohmann::json planes = j["calibration"]["lasers"];
  j["calibration"]["lasers"].erase(1);
  RigConfig config;
  Status s = ParseRigConfig(j, config, "rig");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("$.calibration.lasers: needs the plane_cam of laser \"laser_right\""),
            std::string::npos)
      << s.message();

  j["calibration"]["lasers"] = planes;
  s = ParseRigConfig(j, config, "rig");
  ASSERT_TRUE(s.ok()) << s.ToString();
  VirtualClock clock;
  std::shared_ptr<sim::SimWorld> world;
  ASSERT_TRUE(sim::SimWorld::Create(config, clock, world).ok());
  RigDevices devices;
  s = OpenRigDevices(world, devices);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_NE(devices.range_scanner, nullptr);
  EXPECT_EQ(devices.range_scanner->Name(), "line-laser");
  std::vector<RangeCapture> caps;
  s = devices.range_scanner->Scan(caps);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(caps.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(caps[i].laser, config.range_scanner.lasers[i]);
    EXPECT_EQ(caps[i].scan.rows, config.camera.height);
    EXPECT_EQ(caps[i].scan.cols, config.range_scanner.peaks_per_line);
    EXPECT_GT(caps[i].scan.ValidCount(), 0u) << caps[i].laser;
  }
  EXPECT_FALSE(world->AnyLaserOn());
}

}  // namespace
}  // namespace er::hal
