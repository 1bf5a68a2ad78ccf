#include "host/hull/mask_morphology.h"

#include <opencv2/imgproc.hpp>

namespace er {

cv::Mat Disc(int r) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}); }

void DropSmallBlobs(cv::Mat& fg, int min_px) {
  if (min_px <= 0) return;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  for (int y = 0; y < fg.rows; ++y)
    for (int x = 0; x < fg.cols; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0 && l < n && stats.at<int>(l, cv::CC_STAT_AREA) < min_px) fg.at<std::uint8_t>(y, x) = 0;
    }
}

Mask MaskFromMat(const cv::Mat& fg) {
  Mask m;
  m.width = fg.cols;
  m.height = fg.rows;
  m.data.resize(static_cast<std::size_t>(m.width) * m.height);
  for (int y = 0; y < fg.rows; ++y)
    for (int x = 0; x < fg.cols; ++x) m.data[static_cast<std::size_t>(y) * m.width + x] = fg.at<std::uint8_t>(y, x) ? 1 : 0;
  return m;
}

}  // namespace er
