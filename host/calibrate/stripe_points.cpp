#include "host/calibrate/stripe_points.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace er {

std::vector<Vec3> StripePointsOnBoard(const cv::Mat& on, const cv::Mat& off, const Intrinsics& k,
                                      const Pose3& cam_from_board, const BoardSpec& b, const StripeOptions& o) {
  // max over channels of (on - off), clamped at 0 (saturating subtraction).
  cv::Mat diff;
  cv::subtract(on, off, diff);
  std::vector<cv::Mat> ch;
  cv::split(diff, ch);
  cv::Mat best = ch[0];
  for (std::size_t c = 1; c < ch.size(); ++c) cv::max(best, ch[c], best);
  cv::Mat f;
  best.convertTo(f, CV_32F);
  const Vec3 n = cam_from_board.linear().col(2), t = cam_from_board.translation();
  const Pose3 board_from_cam = cam_from_board.inverse();
  const double m = o.board_margin_mm * 1e-3, w = b.squares_x * b.square_m(), h = b.squares_y * b.square_m();
  std::vector<Vec3> points;
  const int lines = o.vertical ? f.rows : f.cols, len = o.vertical ? f.cols : f.rows;
  for (int l = 0; l < lines; ++l) {
    const float* start = o.vertical ? f.ptr<float>(l) : f.ptr<float>(0) + l;
    const int stride = o.vertical ? 1 : static_cast<int>(f.step1());
    double pos;
    double peak = 0;
    if (!FindStripePeak(start, len, stride, o.threshold, o.window, pos, peak)) continue;
    // Sample i's centre is at i + 0.5 (common/camera_model.h).
    const double u = o.vertical ? pos + 0.5 : l + 0.5, v = o.vertical ? l + 0.5 : pos + 0.5;
    const Vec3 ray = k.Unproject(u, v);
    const double denom = n.dot(ray);
    if (std::abs(denom) < 1e-9) continue;
    const double lambda = n.dot(t) / denom;
    if (lambda <= 0) continue;
    const Vec3 p = lambda * ray, pb = board_from_cam * p;
    if (pb.x() < m || pb.y() < m || pb.x() > w - m || pb.y() > h - m) continue;
    points.push_back(p);
  }
  return points;
}

}  // namespace er
