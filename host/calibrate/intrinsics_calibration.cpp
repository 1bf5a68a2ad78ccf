#include "host/calibrate/intrinsics_calibration.h"

#include <cmath>
#include <cstdio>

#include <opencv2/calib3d.hpp>

#include "common/json_reader.h"

namespace er {
namespace {

constexpr const char* kStdNames[9] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};

double TiltSpreadDeg(const std::vector<Pose3>& cam_from_board) {
  double worst = 0;
  for (std::size_t i = 0; i < cam_from_board.size(); ++i) {
    for (std::size_t j = i + 1; j < cam_from_board.size(); ++j) {
      const Vec3 a = cam_from_board[i].linear().col(2), b = cam_from_board[j].linear().col(2);
      worst = std::max(worst, std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180.0 / M_PI);
    }
  }
  return worst;
}

std::string Fmt(const char* f, double a, double b) {
  char buf[400];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

}  // namespace

Status IntrinsicsOptions::Check() const {
  Problems p;
  if (min_views < 3) p.Add("min_views", "expected >= 3 (calibrateCamera needs several views)");
  if (min_corners < 4) p.Add("min_corners", "expected >= 4 (a homography needs 4 points)");
  if (!(min_tilt_spread_deg >= 0)) p.Add("min_tilt_spread_deg", "expected >= 0");
  if (!(max_focal_rel_std > 0)) p.Add("max_focal_rel_std", "expected > 0");
  if (coverage_cols < 1 || coverage_rows < 1) p.Add("coverage_cols/rows", "expected >= 1");
  return p.ToStatus("calibrate options");
}

double GridCoverage(const std::vector<CalibrationView>& views, int width, int height, int cols, int rows) {
  std::vector<char> hit(static_cast<std::size_t>(cols * rows), 0);
  for (const CalibrationView& v : views) {
    for (const Eigen::Vector2d& p : v.detection.pixels) {
      const int c = static_cast<int>(p.x() / width * cols), r = static_cast<int>(p.y() / height * rows);
      if (c >= 0 && c < cols && r >= 0 && r < rows) hit[static_cast<std::size_t>(r * cols + c)] = 1;
    }
  }
  int n = 0;
  for (char h : hit) n += h;
  return n / static_cast<double>(hit.size());
}

IntrinsicsResult CalibrateIntrinsics(const std::vector<CalibrationView>& views, const BoardSpec& b, int width,
                                     int height, const IntrinsicsOptions& o) {
  if (static_cast<int>(views.size()) < o.min_views)
    throw Error("only " + std::to_string(views.size()) + " usable board view" + (views.size() == 1 ? "" : "s") +
                    ", at least " + std::to_string(o.min_views) + " needed (more images of the board, at varied tilts)",
                Code::kNotFound);
  std::vector<std::vector<cv::Point3f>> object(views.size());
  std::vector<std::vector<cv::Point2f>> image(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    const BoardDetection& d = views[v].detection;
    for (std::size_t i = 0; i < d.ids.size(); ++i) {
      const Vec3 p = BoardCornerPosition(b, d.ids[i]);
      object[v].emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      // The project's pixel centres sit at i + 0.5, OpenCV's at i.
      image[v].emplace_back(static_cast<float>(d.pixels[i].x() - 0.5), static_cast<float>(d.pixels[i].y() - 0.5));
    }
  }
  cv::Mat K, dist, std_intr, std_extr, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  IntrinsicsResult r;
  r.rms_px = cv::calibrateCamera(object, image, cv::Size(width, height), K, dist, rvecs, tvecs, std_intr, std_extr,
                                 per_view, o.fix_k3 ? cv::CALIB_FIX_K3 : 0,
                                 cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  Intrinsics& k = r.camera;
  k.width = width;
  k.height = height;
  k.fx = K.at<double>(0, 0);
  k.fy = K.at<double>(1, 1);
  k.cx = K.at<double>(0, 2) + 0.5;
  k.cy = K.at<double>(1, 2) + 0.5;
  k.k1 = dist.at<double>(0);
  k.k2 = dist.at<double>(1);
  k.p1 = dist.at<double>(2);
  k.p2 = dist.at<double>(3);
  k.k3 = dist.at<double>(4);
  for (int i = 0; i < 9; ++i) r.std_dev[static_cast<std::size_t>(i)] = std_intr.at<double>(i);
  for (std::size_t v = 0; v < views.size(); ++v) {
    r.view_names.push_back(views[v].name);
    r.view_rms_px.push_back(per_view.at<double>(static_cast<int>(v)));
    cv::Mat R;
    cv::Rodrigues(rvecs[v], R);
    Pose3 pose = Pose3::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) pose.linear()(i, j) = R.at<double>(i, j);
      pose.translation()(i) = tvecs[v].at<double>(i);
    }
    r.cam_from_board.push_back(pose);
    std::vector<Eigen::Vector2d> proj;
    for (const cv::Point3f& p : object[v]) proj.push_back(k.Project(pose * Vec3(p.x, p.y, p.z)));
    r.reprojected.push_back(std::move(proj));
  }
  r.coverage = GridCoverage(views, width, height, o.coverage_cols, o.coverage_rows);
  r.tilt_spread_deg = TiltSpreadDeg(r.cam_from_board);
  if (r.tilt_spread_deg < o.min_tilt_spread_deg)
    throw Error(Fmt("the board's tilt hardly changes between views (largest angle between two views' board normals "
                    "%.2f deg, at least %.3g deg needed): the focal length is undetermined; tilt the board by "
                    "20-45 deg in different directions",
                    r.tilt_spread_deg, o.min_tilt_spread_deg),
                Code::kNotFound);
  const double rel = std::max(r.std_dev[0] / k.fx, r.std_dev[1] / k.fy);
  if (!(rel <= o.max_focal_rel_std))
    throw Error(Fmt("the views leave the focal length undetermined (std dev %.3g %% of fx, at most %.3g %% "
                    "allowed): add views with more tilt and corners near the image's edges",
                    rel * 100, o.max_focal_rel_std * 100),
                Code::kNotFound);
  return r;
}

nlohmann::json IntrinsicsResult::ToJson() const {
  nlohmann::json std_dev_j = nlohmann::json::object();
  for (int i = 0; i < 9; ++i) std_dev_j[kStdNames[i]] = std_dev[static_cast<std::size_t>(i)];
  nlohmann::json views = nlohmann::json::array();
  for (std::size_t v = 0; v < view_names.size(); ++v)
    views.push_back({{"image", view_names[v]},
                     {"rms_px", view_rms_px[v]},
                     {"corners", reprojected[v].size()}});
  return {{"rms_px", rms_px},       {"intrinsics_std_dev", std_dev_j}, {"coverage", coverage},
          {"tilt_spread_deg", tilt_spread_deg}, {"views", views}};
}

}  // namespace er
