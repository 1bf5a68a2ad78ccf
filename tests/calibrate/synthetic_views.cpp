#include "synthetic_views.h"

#include <cmath>
#include <cstdio>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace er::test {
namespace {

constexpr int kSamples = 2;  // per pixel along each axis

Vec3 BoardCentre(const SyntheticBoard& b) {
  return Vec3(b.squares_x * b.square_m / 2, b.squares_y * b.square_m / 2, 0);
}

// cam_from_board with the board's centre at distance `dist` along the ray through pixel (u, v),
// tilted by `tilt_deg` about an in-plane axis at `axis_deg`, turned by `spin_deg` about its normal.
Pose3 PoseAt(const Intrinsics& k, const SyntheticBoard& b, double u, double v, double dist, double tilt_deg,
             double axis_deg, double spin_deg) {
  const double a = axis_deg * M_PI / 180;
  const Mat3 R = (Eigen::AngleAxisd(tilt_deg * M_PI / 180, Vec3(std::cos(a), std::sin(a), 0)) *
                  Eigen::AngleAxisd(spin_deg * M_PI / 180, Vec3::UnitZ()))
                     .toRotationMatrix();
  const Vec3 centre_cam = k.Pinhole().Unproject(u, v).normalized() * dist;
  Pose3 p = Pose3::Identity();
  p.linear() = R;
  p.translation() = centre_cam - R * BoardCentre(b);
  return p;
}

}  // namespace

Intrinsics TrueLens() {
  Intrinsics k;
  k.width = 1280;
  k.height = 960;
  k.fx = 1050.0;
  k.fy = 1046.0;
  k.cx = 652.3;
  k.cy = 474.8;
  k.k1 = -0.27;
  k.k2 = 0.11;
  k.p1 = 0.0007;
  k.p2 = -0.0004;
  k.k3 = -0.02;
  return k;
}

std::vector<Pose3> VariedPoses(const Intrinsics& k, const SyntheticBoard& b, int n, double spread) {
  std::vector<Pose3> poses;
  // Board centres on a 5 x 4 pattern over the image, the outer ones half off the image so the
  // corners reach its edges; tilts of 25-40 deg about axes that turn from view to view.
  const double us[5] = {0.12, 0.31, 0.5, 0.69, 0.88}, vs[4] = {0.13, 0.38, 0.62, 0.87};
  for (int i = 0; i < n; ++i) {
    const double u = (0.5 + spread * (us[i % 5] - 0.5)) * k.width;
    const double v = (0.5 + spread * (vs[(i / 5 + i) % 4] - 0.5)) * k.height;
    const double tilt = 25 + 15 * ((i * 7) % 4) / 3.0;
    const double axis = (i * 67) % 360;
    const double spin = ((i * 37) % 40) - 20;
    const double dist = 0.30 + 0.08 * ((i * 3) % 5) / 4.0;
    poses.push_back(PoseAt(k, b, u, v, dist, tilt, axis, spin));
  }
  return poses;
}

std::vector<Pose3> ParallelPoses(const Intrinsics& k, const SyntheticBoard& b, int n) {
  std::vector<Pose3> poses;
  for (int i = 0; i < n; ++i) {
    const double u = (0.3 + 0.4 * (i % 3) / 2.0) * k.width, v = (0.35 + 0.3 * (i % 2)) * k.height;
    // The same orientation every time, only the place and distance change.
    Pose3 p = PoseAt(k, b, u, v, 0.38 + 0.02 * (i % 4), 0, 0, 0);
    p.linear() = Mat3::Identity();
    p.translation() = k.Pinhole().Unproject(u, v).normalized() * (0.38 + 0.02 * (i % 4)) - BoardCentre(b);
    poses.push_back(p);
  }
  return poses;
}

SyntheticSet RenderViews(const Intrinsics& truth, const SyntheticBoard& b, const std::vector<Pose3>& poses,
                         double noise_sigma, unsigned seed) {
  const cv::Ptr<cv::aruco::CharucoBoard> board =
      cv::aruco::CharucoBoard::create(b.squares_x, b.squares_y, static_cast<float>(b.square_m),
                                      static_cast<float>(b.marker_m),
                                      cv::aruco::getPredefinedDictionary(b.dictionary));
  const double ppm = b.px_per_mm * 1e3;  // drawing pixels per metre
  cv::Mat drawing;
  const cv::Size size(static_cast<int>(std::lround(b.squares_x * b.square_m * ppm)),
                      static_cast<int>(std::lround(b.squares_y * b.square_m * ppm)));
  if (b.chessboard) {
    drawing = cv::Mat(size, CV_8U, cv::Scalar(255));
    const int sq = static_cast<int>(std::lround(b.square_m * ppm));
    for (int y = 0; y < b.squares_y; ++y)
      for (int x = 0; x < b.squares_x; ++x)
        if ((x + y) % 2 == 0) drawing(cv::Rect(x * sq, y * sq, sq, sq)).setTo(0);
  } else {
    board->draw(size, drawing, 0, 1);
  }
  // Every sample's ray, once for all views.
  const int W = truth.width * kSamples, H = truth.height * kSamples;
  std::vector<Eigen::Vector3f> rays(static_cast<std::size_t>(W) * H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      rays[static_cast<std::size_t>(y) * W + x] =
          truth.Unproject((x + 0.5) / kSamples, (y + 0.5) / kSamples).cast<float>();
  SyntheticSet s;
  s.truth = truth;
  s.cam_from_board = poses;
  cv::RNG rng(seed);
  const double bw = b.squares_x * b.square_m, bh = b.squares_y * b.square_m;
  for (const Pose3& pose : poses) {
    const Vec3 n = pose.linear().col(2), t = pose.translation();
    const Mat3 Rt = pose.linear().transpose();
    cv::Mat fine(H, W, CV_32F);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const Vec3 r = rays[static_cast<std::size_t>(y) * W + x].cast<double>();
        const double lambda = n.dot(t) / n.dot(r);
        const Vec3 pb = Rt * (lambda * r - t);
        float value = 0.30f;  // the table behind the board
        if (lambda > 0 && pb.x() > -b.paper_margin_m && pb.y() > -b.paper_margin_m &&
            pb.x() < bw + b.paper_margin_m && pb.y() < bh + b.paper_margin_m) {
          value = 1.0f;  // paper
          const double dx = pb.x() * ppm - 0.5, dy = pb.y() * ppm - 0.5;  // drawing's pixel centres at integers
          if (dx >= 0 && dy >= 0 && dx < drawing.cols - 1 && dy < drawing.rows - 1) {
            const int ix = static_cast<int>(dx), iy = static_cast<int>(dy);
            const double fx = dx - ix, fy = dy - iy;
            const double v = (1 - fy) * ((1 - fx) * drawing.at<uchar>(iy, ix) + fx * drawing.at<uchar>(iy, ix + 1)) +
                             fy * ((1 - fx) * drawing.at<uchar>(iy + 1, ix) + fx * drawing.at<uchar>(iy + 1, ix + 1));
            value = static_cast<float>(v / 255.0);
          }
        }
        fine.at<float>(y, x) = value;
      }
    }
    cv::Mat px;
    cv::resize(fine, px, cv::Size(truth.width, truth.height), 0, 0, cv::INTER_AREA);  // box over the samples
    cv::GaussianBlur(px, px, cv::Size(0, 0), 0.7);
    cv::Mat img(px.size(), CV_32F);
    px.convertTo(img, CV_32F, 190.0, 30.0);  // black ink at 30, white paper at 220
    cv::Mat noise(img.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
    img += noise;
    cv::Mat out;
    img.convertTo(out, CV_8U);
    s.images.push_back(out);
  }
  return s;
}

void WriteViews(const SyntheticSet& s, const std::string& dir) {
  for (std::size_t i = 0; i < s.images.size(); ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/view_%02zu.png", i);
    cv::imwrite(dir + name, s.images[i]);
  }
}

}  // namespace er::test
