// The simulator's lens held against OpenCV's: the ChArUco board rendered on the table through a
// distorted, off-centre true lens, its corners detected by OpenCV (detectMarkers,
// interpolateCornersCharuco with sub-pixel refinement), and compared with cv::projectPoints of
// the board's 3-D corners at the true pose with the true K and distortion. One sign error in
// the render (distortion, pixel centres, the board's frame) shows here as pixels, not 0.05.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "hal/rig_devices.h"
#include "hal/sim/sim_board.h"
#include "hal/sim/sim_calibration.h"
#include "hal/sim/sim_camera.h"
#include "hal/sim/sim_world.h"
#include "tests/hal/sim_rig_config.h"

namespace er::hal::sim {
namespace {

RigConfig BoardRig() {
  RigConfig c = test::PerfectMechanicsConfig();
  c.sim.true_cam_from_table.reset();
  Intrinsics k = c.calibration.camera;
  k.k1 = -0.1;
  k.k2 = 0.015;
  k.p1 = 0.0008;
  k.cx += 9.25;
  k.cy -= 6.5;
  c.sim.true_camera = k;
  c.sim.camera_noise_sigma = 0;
  c.sim.supersample = 4;
  SimConfig::Board b;
  // Large enough to reach where the lens distorts by a pixel.
  b.spec = {{"type", "charuco"}, {"squares_x", 9}, {"squares_y", 7}, {"square_mm", 30.0},
            {"marker_mm", 22.0}, {"dictionary", "DICT_5X5_100"}, {"table_offset_mm", 0.0}};
  b.tilts_deg = {20.0, 40.0};
  c.sim.board = b;
  return c;
}

struct Residuals {
  std::vector<double> px;
  double dx = 0, dy = 0;  // mean detected - projected, per tilt summed
};

// Renders the board at tilt `tilt` and table angle 0; the detected corners' distances to the
// projected truth.
void Measure(const RigConfig& c, int tilt, Residuals& out) {
  VirtualClock clock;
  std::shared_ptr<SimWorld> world;
  Status s = SimWorld::Create(c, clock, world);
  if (s.code() == Code::kUnsupported) GTEST_SKIP() << "built without the renderer";
  ASSERT_TRUE(s.ok()) << s.ToString();
  world->setup = Subject::kBoard;
  world->board_tilt = tilt;
  SimCamera cam(*world);
  ASSERT_TRUE(cam.Start().ok());
  CameraFrame f;
  ASSERT_TRUE(cam.Capture(f, Ms(1000)).ok());
  cv::Mat rgb(f.height, f.width, CV_8UC3, f.data.data()), grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);

  SimBoard board;
  ASSERT_TRUE(LoadSimBoard(*c.sim.board, board).ok());
  const SimBoardSpec& spec = board.spec;
  cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100);
  cv::Ptr<cv::aruco::CharucoBoard> cb = cv::aruco::CharucoBoard::create(
      spec.squares_x, spec.squares_y, static_cast<float>(spec.square_mm * 1e-3),
      static_cast<float>(spec.marker_mm * 1e-3), dict);
  std::vector<std::vector<cv::Point2f>> markers;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, dict, markers, marker_ids);
  ASSERT_GE(marker_ids.size(), 12u) << "markers found";
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(markers, marker_ids, grey, cb, corners, ids);
  // interpolateCornersCharuco's refinement window follows the markers' (integer contour)
  // corners; a fixed-window cornerSubPix on each corner is the measurement.
  cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));

  // The truth, through OpenCV's model: K with OpenCV's pixel centres (cx - 0.5), the same
  // distortion, the board's corners at the true pose.
  const Intrinsics& k = TrueCamera(c);
  const cv::Matx33d K(k.fx, 0, k.cx - 0.5, 0, k.fy, k.cy - 0.5, 0, 0, 1);
  const std::vector<double> dist{k.k1, k.k2, k.p1, k.p2, k.k3};
  const Pose3 cam_from_board = TrueCamFromTable(c) * TableFromWorld(0.0) *
                               WorldFromBoard(board, board.tilts_deg[tilt]);
  const std::vector<Vec3> all = BoardCorners(spec);
  std::vector<cv::Point3d> obj;
  for (int id : ids) {
    const Vec3 p = cam_from_board * all[id];
    obj.emplace_back(p.x(), p.y(), p.z());
  }
  std::vector<cv::Point2d> proj;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, proj);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    out.px.push_back(std::hypot(corners[i].x - proj[i].x, corners[i].y - proj[i].y));
    out.dx += (corners[i].x - proj[i].x) / ids.size();
    out.dy += (corners[i].y - proj[i].y) / ids.size();
  }
  // The distortion matters here: the same corners through a lens without it land elsewhere.
  std::vector<cv::Point2d> pinhole;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, std::vector<double>(5, 0.0), pinhole);
  double moved = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) moved = std::max(moved, cv::norm(pinhole[i] - proj[i]));
  EXPECT_GT(moved, 0.5) << "the board sits where the lens barely distorts (10x the tolerance)";
}

TEST(SimBoardLens, RenderedCornersMatchOpenCvsProjectionOfTheTruePose) {
  const RigConfig c = BoardRig();
  Residuals r;
  for (int tilt : {0, 1}) {
    Measure(c, tilt, r);
    if (HasFatalFailure() || IsSkipped()) return;
  }
  std::vector<double> v = r.px;
  std::sort(v.begin(), v.end());
  const double median = v[v.size() / 2], max = v.back();
  std::printf("%zu corners at 2 tilts: |detected - projectPoints| median %.4f px, max %.4f px "
              "(mean offset %.3f, %.3f)\n",
              v.size(), median, max, r.dx / 2, r.dy / 2);
  EXPECT_LT(median, 0.05);
  EXPECT_LT(max, 0.2);
}

}  // namespace
}  // namespace er::hal::sim
