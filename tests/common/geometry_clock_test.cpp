#include <gtest/gtest.h>

#include <thread>

#include "common/clock.h"
#include "common/geometry.h"

namespace er {
namespace {

TEST(Geometry, TableFromWorldTurnsCounterClockwise) {
  const Vec3 p = TableFromWorld(90.0) * Vec3(1, 0, 0);
  EXPECT_NEAR(p.x(), 0, 1e-12);
  EXPECT_NEAR(p.y(), 1, 1e-12);
}

TEST(Geometry, LookAtPutsTargetOnTheOpticalAxis) {
  const Vec3 eye(0, -0.5, 0.3), target(0, 0, 0.1);
  const Pose3 cam_from_table = LookAt(eye, target, Vec3::UnitZ());
  const Vec3 t = cam_from_table * target;
  EXPECT_NEAR(t.x(), 0, 1e-12);
  EXPECT_NEAR(t.y(), 0, 1e-12);
  EXPECT_NEAR(t.z(), (target - eye).norm(), 1e-12);
  // Up in the world is up in the image (negative image y).
  EXPECT_LT((cam_from_table * (target + Vec3(0, 0, 0.05))).y(), 0);
  EXPECT_NEAR(cam_from_table.linear().determinant(), 1.0, 1e-12);
}

TEST(Geometry, PoseJsonRoundTripAndErrors) {
  const Pose3 p = PoseFromRotVec(Vec3(0.1, -0.2, 0.3), Vec3(1, 2, 3));
  Pose3 q;
  ASSERT_TRUE(PoseFromJson(PoseToJson(p), q, "$.p").ok());
  EXPECT_TRUE(p.isApprox(q, 1e-12));
  auto j = PoseToJson(p);
  j[12] = 1.0;
  EXPECT_NE(PoseFromJson(j, q, "$.p").message().find("last row"), std::string::npos);
  j = PoseToJson(p);
  j[3] = "x";
  EXPECT_NE(PoseFromJson(j, q, "$.p").message().find("$.p[3]: expected a number"),
            std::string::npos);
}

TEST(Geometry, IntrinsicsProjectUnproject) {
  Intrinsics k;
  const Vec3 p(0.1, -0.05, 0.8);
  const auto uv = k.Project(p);
  const Vec3 ray = k.Unproject(uv.x(), uv.y()) * p.z();
  EXPECT_TRUE(ray.isApprox(p, 1e-12));
}

TEST(Clock, VirtualClockJumpsAndNeverGoesBack) {
  VirtualClock clock(100);
  clock.SleepUntil(500);
  EXPECT_EQ(clock.Now(), 500);
  clock.SleepUntil(200);
  EXPECT_EQ(clock.Now(), 500);
  clock.Advance(Ms(2));
  EXPECT_EQ(clock.Now(), 500 + 2'000'000);
}

TEST(Clock, RealClockSleepsUntilAnAbsoluteTime) {
  RealClock clock;
  const Nanos t0 = clock.Now();
  clock.SleepUntil(t0 + Ms(20));
  const Nanos dt = clock.Now() - t0;
  EXPECT_GE(dt, Ms(20));
  EXPECT_LT(dt, Ms(500));  // generous: a loaded CI machine
}

}  // namespace
}  // namespace er
