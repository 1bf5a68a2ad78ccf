#include "host/calibrate/light_samples.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/srgb.h"
#include "host/calibrate/board_cv.h"

namespace er {

Status LightSampleOptions::Check() const {
  if (stride_px < 1) return {Code::kInvalidArgument, "stride_px: at least 1"};
  if (ink_margin_px < 0) return {Code::kInvalidArgument, "ink_margin_px: expected >= 0"};
  if (max_level < 2 || max_level > 256) return {Code::kInvalidArgument, "max_level: expected 2 .. 256"};
  if (texels_per_mm <= 0) return {Code::kInvalidArgument, "texels_per_mm: expected > 0"};
  return Status::Ok();
}

WhitePaper::WhitePaper(const BoardSpec& b, double texels_per_mm) : texels_per_m_(texels_per_mm * 1e3) {
  const int w = static_cast<int>(std::lround(b.squares_x * b.square_mm * texels_per_mm));
  const int h = static_cast<int>(std::lround(b.squares_y * b.square_mm * texels_per_mm));
  cv::Mat pattern;
  // The print's drawing (board_svg, the simulator's texture): no margin, one-bit marker border.
  MakeCharucoBoard(b)->draw(cv::Size(w, h), pattern, 0, 1);
  // A ring of ink around the pattern: distances also stop at its edge.
  cv::Mat framed;
  cv::copyMakeBorder(pattern, framed, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat white = framed > 127, dist;
  cv::distanceTransform(white, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  dist_m_ = dist(cv::Rect(1, 1, w, h)) / texels_per_m_;
}

double WhitePaper::InkDistanceM(double x, double y) const {
  const int i = static_cast<int>(std::floor(x * texels_per_m_)), j = static_cast<int>(std::floor(y * texels_per_m_));
  if (i < 0 || j < 0 || i >= dist_m_.cols || j >= dist_m_.rows) return 0;
  return dist_m_.at<float>(j, i);
}

ShadingSampler::ShadingSampler(const BoardSpec& b, const Intrinsics& k, const Photometry& photometry,
                               const LightSampleOptions& o)
    : board_(b), k_(k), o_(o), paper_(b, o.texels_per_mm), photometry_(photometry) {
  rays_.resize(static_cast<std::size_t>(k.width) * k.height);
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x)
      rays_[static_cast<std::size_t>(y) * k.width + x] = k.Unproject(x + 0.5, y + 0.5).cast<float>();
  for (int c = 0; c < 3; ++c)
    for (int v = 0; v < 256; ++v) linear_[c][v] = photometry_.InverseResponse(v) / photometry_.white_balance[c];
}

std::vector<ShadingSample> ShadingSampler::Sample(const cv::Mat& bgr, const Pose3& cam_from_board,
                                                  const Pose3& table_from_cam) const {
  std::vector<ShadingSample> out;
  if (bgr.type() != CV_8UC3 || bgr.cols != k_.width || bgr.rows != k_.height) return out;
  const Mat3 r = cam_from_board.linear();
  const Vec3 t = cam_from_board.translation();
  const Vec3 nz = r.col(2);               // the board frame's z: into the board
  const double plane = nz.dot(t);         // n.X = plane on the board
  // The printed face looks at the camera: its normal is -z, on the camera's side.
  const Vec3 n_cam = plane > 0 ? Vec3(-nz) : nz;
  const Vec3 n_table = table_from_cam.linear() * n_cam;
  const double w = board_.squares_x * board_.square_m(), h = board_.squares_y * board_.square_m();
  // The pixels the pattern can cover: the bounding box of its projected outline.
  double u0 = k_.width, v0 = k_.height, u1 = 0, v1 = 0;
  for (const Vec3& c : {Vec3(0, 0, 0), Vec3(w, 0, 0), Vec3(0, h, 0), Vec3(w, h, 0)}) {
    const Eigen::Vector2d q = k_.Project(cam_from_board * c);
    u0 = std::min(u0, q.x());
    v0 = std::min(v0, q.y());
    u1 = std::max(u1, q.x());
    v1 = std::max(v1, q.y());
  }
  const int x0 = std::max(0, static_cast<int>(u0)), x1 = std::min(k_.width - 1, static_cast<int>(u1));
  const int y0 = std::max(0, static_cast<int>(v0)), y1 = std::min(k_.height - 1, static_cast<int>(v1));
  const double reach = std::sqrt(0.5) + o_.ink_margin_px;  // in pixel footprints
  for (int y = y0; y <= y1; y += o_.stride_px) {
    for (int x = x0; x <= x1; x += o_.stride_px) {
      const Vec3 ray = rays_[static_cast<std::size_t>(y) * k_.width + x].cast<double>();
      const double along = nz.dot(ray);
      if (std::abs(along) < 1e-6) continue;
      const Vec3 x_cam = ray * (plane / along);
      const Vec3 x_board = r.transpose() * (x_cam - t);
      // One pixel's footprint on the board: its angular size, stretched by the obliquity.
      const double footprint = x_cam.norm() / k_.fx * ray.norm() / std::abs(along);
      if (paper_.InkDistanceM(x_board.x(), x_board.y()) < reach * footprint) continue;
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      if (p[0] >= o_.max_level || p[1] >= o_.max_level || p[2] >= o_.max_level) continue;
      const double flat = photometry_.Vignetting(x + 0.5, y + 0.5);
      out.push_back({table_from_cam * x_cam, n_table, (linear_[2][p[0]] + linear_[1][p[1]] + linear_[0][p[2]]) / (3 * flat)});
    }
  }
  return out;
}

}  // namespace er
