// The rig-sweep math on synthetic truth: the table axis and cam_from_table from board poses at
// many table angles, the laser plane from stripe points, stripe points from on/off frames.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/calib3d.hpp>

#include "common/board_spec.h"
#include "host/calibrate/plane_fit.h"
#include "host/calibrate/stripe_points.h"
#include "host/calibrate/table_axis.h"
#include "synthetic_views.h"

namespace er {
namespace {

constexpr double kDeg = M_PI / 180;

BoardSpec SweepBoard() {
  BoardSpec b;  // 7 x 5, 30 mm
  b.table_offset_mm = 12.0;
  return b;
}

Pose3 TrueCamFromTable() { return LookAt(Vec3(0.05, -0.55, 0.30), Vec3(0, 0, 0.08), Vec3(0, 0, 1)); }

// The board standing upright on the table (sweep 0) or leant back by 15 deg on a stand (sweep 1):
// its printed face towards -y, its lowest inner-corner row table_offset_mm above the surface.
Pose3 WorldFromBoard(const BoardSpec& b, int sweep) {
  Pose3 p = Pose3::Identity();
  p.linear().col(0) = Vec3(1, 0, 0);
  p.linear().col(1) = Vec3(0, 0, -1);  // board y runs down the page
  p.linear().col(2) = Vec3(0, 1, 0);
  p.translation() = Vec3(-b.squares_x * b.square_m() / 2, 0.02, b.table_offset_mm * 1e-3 + b.inner_y() * b.square_m());
  if (sweep == 1) {
    Pose3 lean = Pose3::Identity();
    lean.linear() = Eigen::AngleAxisd(15 * kDeg, Vec3::UnitX()).toRotationMatrix();
    lean.translation() = Vec3(0.01, 0.03, 0.02);
    p = lean * p;
  }
  return p;
}

Pose3 TrueCamFromBoard(const BoardSpec& b, int sweep, double angle_deg) {
  return TrueCamFromTable() * TableFromWorld(angle_deg) * WorldFromBoard(b, sweep);
}

// The pose a detector would measure: the corners projected through a pinhole, 0.1 px of noise,
// solvePnP.
Pose3 MeasuredPose(const BoardSpec& b, const Pose3& truth, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, 0.1);
  const double f = 1000, cx = 640, cy = 480;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const BoardCorner& c : BoardCorners(b)) {
    const Vec3 p = truth * c.position;
    obj.emplace_back(c.position.x(), c.position.y(), 0);
    img.emplace_back(f * p.x() / p.z() + cx + noise(rng), f * p.y() / p.z() + cy + noise(rng));
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << f, 0, cx, 0, f, cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  cv::solvePnP(obj, img, K, cv::Mat(), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Pose3 p = Pose3::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.linear()(i, j) = R.at<double>(i, j);
  p.translation() = Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return p;
}

std::vector<SweepStop> Sweep(const BoardSpec& b, double angle_sign = 1) {
  std::mt19937 rng(3);
  std::vector<SweepStop> stops;
  for (double a = -40; a <= 40; a += 2.5)
    stops.push_back({0, angle_sign * a, MeasuredPose(b, TrueCamFromBoard(b, 0, a), rng)});
  for (double a = -30; a <= 30; a += 3)
    stops.push_back({1, angle_sign * a, MeasuredPose(b, TrueCamFromBoard(b, 1, a), rng)});
  return stops;
}

double AngleDeg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

TEST(TableAxis, RecoversTheAxisAndCamFromTable) {
  const BoardSpec b = SweepBoard();
  const TableAxisFit f = FitTableAxis(Sweep(b), b);
  const Pose3 truth = TrueCamFromTable();
  const double axis_err = AngleDeg(f.axis_cam, truth.linear().col(2));
  const double origin_err_mm = (f.cam_from_table.translation() - truth.translation()).norm() * 1e3;
  const double rot_err = Eigen::AngleAxisd(f.cam_from_table.linear().transpose() * truth.linear()).angle() / kDeg;
  std::printf("axis %.4f deg, origin %.4f mm, rotation %.4f deg; plane rms %.4f mm, circle rms %.4f mm, "
              "angles %.4f deg, %d tracks\n",
              axis_err, origin_err_mm, rot_err, f.plane_rms_mm, f.circle_rms_mm, f.angle_rms_deg,
              f.tracks);
  EXPECT_LE(axis_err, 0.05);
  EXPECT_LE(origin_err_mm, 0.2);
  EXPECT_LE(rot_err, 0.1);  // x from the board at angle 0
  EXPECT_EQ(f.tracks, 2 * b.corner_count());
  EXPECT_LT(f.circle_rms_mm, 0.2);
  // 0.1 px on 24 corners turns a board's measured pose by a few hundredths of a degree.
  EXPECT_LT(f.angle_rms_deg, 0.1);
}

TEST(TableAxis, AStopAtTheWrongAngleShowsInTheAngleResidual) {
  const BoardSpec b = SweepBoard();
  std::vector<SweepStop> stops = Sweep(b);
  stops[5].angle_deg += 1.0;  // lost steps: the table is 1 deg short of its tagged angle
  const TableAxisFit f = FitTableAxis(stops, b);
  EXPECT_GT(f.angle_rms_deg, 0.15);
}

TEST(TableAxis, ATableTurningTheOtherWayIsRefused) {
  const BoardSpec b = SweepBoard();
  try {
    FitTableAxis(Sweep(b, -1), b);
    FAIL() << "a table whose angle grows clockwise was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("clockwise"), std::string::npos) << e.what();
  }
}

TEST(TableAxis, TooNarrowASweepIsRefused) {
  const BoardSpec b = SweepBoard();
  std::mt19937 rng(1);
  std::vector<SweepStop> stops;
  for (int a = 0; a <= 6; a += 2) stops.push_back({0, double(a), MeasuredPose(b, TrueCamFromBoard(b, 0, a), rng)});
  EXPECT_THROW(FitTableAxis(stops, b), Error);
}

// A laser plane through the axis, turned 30 deg from the camera's side; camera frame.
void TrueLaserPlane(Vec3& n, double& d) {
  const Pose3 c = TrueCamFromTable();
  n = c.linear() * Vec3(std::cos(30 * kDeg), std::sin(30 * kDeg), 0);
  d = -n.dot(c.translation());
  if (d < 0) {
    n = -n;
    d = -d;
  }
}

TEST(PlaneFit, FindsTheLaserPlaneAmongOutliers) {
  Vec3 n;
  double d;
  TrueLaserPlane(n, d);
  const BoardSpec b = SweepBoard();
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 1e-4);  // 0.1 mm
  std::uniform_real_distribution<double> uni(-0.05, 0.05);
  std::vector<Vec3> pts;
  // Both placements: an upright board's stripes all run parallel to the axis, the leant board's
  // cross them, so together they span the plane.
  for (int i = 0; i < 12; ++i) {
    // The stripe: the board plane meets the laser plane along a line; sample it on the board.
    const int a = -40 + 8 * (i % 6) + (i / 6) * 4;
    const Pose3 pose = TrueCamFromBoard(b, i / 6, a);
    const Vec3 bn = pose.linear().col(2), bp = pose.translation();
    const Vec3 dir = bn.cross(n).normalized();
    // A point on both planes: least-norm solution of [n; bn] x = [-d; bn.bp].
    Eigen::Matrix<double, 2, 3> A;
    A.row(0) = n.transpose();
    A.row(1) = bn.transpose();
    const Vec3 on = A.transpose() * (A * A.transpose()).inverse() * Eigen::Vector2d(-d, bn.dot(bp));
      for (int j = -40; j <= 40; ++j) {
      pts.push_back(on + dir * (j * 0.002) + Vec3(noise(rng), noise(rng), noise(rng)));
      if (j % 10 == 0) pts.push_back(on + Vec3(uni(rng), uni(rng), uni(rng)));  // reflections, stray light
    }
  }
  const PlaneFit f = FitPlaneRansac(pts, PlaneFitOptions{});
  const double normal_err = AngleDeg(f.normal, n), offset_err_mm = std::abs(f.d - d) * 1e3;
  std::printf("plane: normal %.4f deg, offset %.4f mm, rms %.4f mm, %d of %d inliers\n", normal_err, offset_err_mm,
              f.rms_mm, f.inliers, f.points);
  EXPECT_LE(normal_err, 0.05);
  EXPECT_LE(offset_err_mm, 0.2);
  EXPECT_GE(f.d, 0);
  EXPECT_LT(f.inliers, f.points);  // the outliers are out
  EXPECT_GE(f.inliers, 12 * 81 * 95 / 100);
}

TEST(PlaneFit, RefusesPointsWithoutAPlane) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> uni(-0.1, 0.1);
  std::vector<Vec3> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(uni(rng), uni(rng), 0.5 + uni(rng));
  EXPECT_THROW(FitPlaneRansac(pts, PlaneFitOptions{}), Error);
}

// Laser-off and laser-on frames of the board through a distorted lens: the board a flat grey,
// the stripe a Gaussian of 0.4 mm sigma across the laser plane, 2 x 2 samples per pixel.
void RenderStripe(const Intrinsics& k, const BoardSpec& b, const Pose3& cam_from_board, const Vec3& n, double d,
                  cv::Mat& off, cv::Mat& on) {
  off.create(k.height, k.width, CV_8UC3);
  on.create(k.height, k.width, CV_8UC3);
  const Vec3 bn = cam_from_board.linear().col(2), bt = cam_from_board.translation();
  const Pose3 board_from_cam = cam_from_board.inverse();
  const double w = b.squares_x * b.square_m(), h = b.squares_y * b.square_m();
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 1.0);
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      double base = 0, stripe = 0;
      for (int s = 0; s < 4; ++s) {
        const Vec3 ray = k.Unproject(x + 0.25 + 0.5 * (s % 2), y + 0.25 + 0.5 * (s / 2));
        const double lambda = bn.dot(bt) / bn.dot(ray);
        const Vec3 p = lambda * ray, pb = board_from_cam * p;
        const bool on_board = lambda > 0 && pb.x() > 0 && pb.y() > 0 && pb.x() < w && pb.y() < h;
        base += (on_board ? 110.0 : 40.0) / 4;
        if (on_board) {
          const double dist = n.dot(p) + d;
          stripe += 120.0 * std::exp(-dist * dist / (2 * 0.0004 * 0.0004)) / 4;
        }
      }
      const double o = base + noise(rng), l = base + stripe + noise(rng);
      off.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(o));
      on.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(o), cv::saturate_cast<uchar>(o),
                                         cv::saturate_cast<uchar>(l));  // a red laser
    }
  }
}

TEST(StripePoints, LandOnTheLaserPlaneAndFitIt) {
  Vec3 n;
  double d;
  TrueLaserPlane(n, d);
  const BoardSpec b = SweepBoard();
  const Intrinsics k = test::TrueLens();
  std::vector<Vec3> all;
  for (int a : {-30, -10, 10, 30}) {
    const Pose3 pose = TrueCamFromBoard(b, 0, a);
    cv::Mat off, on;
    RenderStripe(k, b, pose, n, d, off, on);
    StripeOptions o;
    o.board_margin_mm = 2;
    const std::vector<Vec3> pts = StripePointsOnBoard(on, off, k, pose, b, o);
    double worst = 0, ss = 0;
    for (const Vec3& p : pts) {
      worst = std::max(worst, std::abs(n.dot(p) + d));
      ss += std::pow(n.dot(p) + d, 2);
    }
    std::printf("angle %d: %zu stripe points, rms %.4f mm, worst %.4f mm off the plane\n", a, pts.size(),
                std::sqrt(ss / pts.size()) * 1e3, worst * 1e3);
    EXPECT_GT(pts.size(), 150u) << a;
    EXPECT_LT(std::sqrt(ss / pts.size()) * 1e3, 0.1) << a;
    all.insert(all.end(), pts.begin(), pts.end());
  }
  const PlaneFit f = FitPlaneRansac(all, PlaneFitOptions{});
  const double normal_err = AngleDeg(f.normal, n), offset_err_mm = std::abs(f.d - d) * 1e3;
  std::printf("plane from stripes: normal %.4f deg, offset %.4f mm, rms %.4f mm\n", normal_err, offset_err_mm, f.rms_mm);
  EXPECT_LE(normal_err, 0.05);
  EXPECT_LE(offset_err_mm, 0.2);
}

TEST(StripePoints, PeakIsTheCentreOfMass) {
  const float v[7] = {0, 0, 10, 40, 30, 0, 0};
  double pos, peak;
  ASSERT_TRUE(FindStripePeak(v, 7, 1, 20, 3, pos, peak));
  // weights value - 10: 0, 30, 20 at 2, 3, 4
  EXPECT_NEAR(pos, (30 * 3 + 20 * 4) / 50.0, 1e-12);
  EXPECT_FALSE(FindStripePeak(v, 7, 1, 50, 3, pos, peak));
}

}  // namespace
}  // namespace er
