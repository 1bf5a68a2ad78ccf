#include "host/calibrate/residual_picture.h"

#include <algorithm>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace er {

cv::Mat ResidualPicture(const std::vector<cv::Mat>& images, const std::vector<CalibrationView>& views,
                        const IntrinsicsResult& r, double gain, int max_views, int tile_width) {
  const int n = static_cast<int>(std::min<std::size_t>(images.size(), static_cast<std::size_t>(max_views)));
  if (n == 0) return {};
  const int cols = n == 1 ? 1 : 2, rows = (n + cols - 1) / cols;
  const double scale = std::min(1.0, tile_width / static_cast<double>(images[0].cols));
  const cv::Size tile(static_cast<int>(images[0].cols * scale), static_cast<int>(images[0].rows * scale));
  cv::Mat mosaic(tile.height * rows, tile.width * cols, CV_8UC3, cv::Scalar(0, 0, 0));
  // The worst view first (what to look at), then views spread over the set.
  const std::size_t worst = static_cast<std::size_t>(
      std::max_element(r.view_rms_px.begin(), r.view_rms_px.end()) - r.view_rms_px.begin());
  std::vector<std::size_t> chosen{worst};
  for (int t = 1; t < n; ++t) {
    std::size_t v = n == 2 ? (worst == 0 ? images.size() - 1 : 0) : static_cast<std::size_t>(t - 1) * (images.size() - 1) / (n - 2);
    // Each view once: step past the ones already shown.
    while (std::find(chosen.begin(), chosen.end(), v) != chosen.end()) v = (v + 1) % images.size();
    chosen.push_back(v);
  }
  for (int t = 0; t < n; ++t) {
    const std::size_t v = chosen[static_cast<std::size_t>(t)];
    cv::Mat bgr, small;
    if (images[v].channels() == 1) cv::cvtColor(images[v], bgr, cv::COLOR_GRAY2BGR); else bgr = images[v];
    cv::resize(bgr, small, tile, 0, 0, cv::INTER_AREA);
    const BoardDetection& d = views[v].detection;
    for (std::size_t i = 0; i < d.pixels.size(); ++i) {
      // Project pixels (centres at i + 0.5) to the scaled tile's OpenCV coordinates.
      const Eigen::Vector2d p = d.pixels[i] * scale - Eigen::Vector2d(0.5, 0.5);
      const Eigen::Vector2d q = p + (r.reprojected[v][i] - d.pixels[i]) * gain * scale;
      cv::line(small, cv::Point2d(p.x(), p.y()), cv::Point2d(q.x(), q.y()), cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
      cv::circle(small, cv::Point2d(p.x(), p.y()), 2, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
    }
    char label[200];
    std::snprintf(label, sizeof label, "%s  rms %.3f px  (errors x%g)", views[v].name.c_str(), r.view_rms_px[v], gain);
    cv::putText(small, label, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
    small.copyTo(mosaic(cv::Rect((t % cols) * tile.width, (t / cols) * tile.height, tile.width, tile.height)));
  }
  return mosaic;
}

}  // namespace er
