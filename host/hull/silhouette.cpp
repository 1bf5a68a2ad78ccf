#include "host/hull/silhouette.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "host/hull/mask_morphology.h"

namespace er {

Status SilhouetteOptions::Check() const {
  if (!(threshold > 0.0 && threshold < 1.0))
    return {Code::kInvalidArgument, "silhouette threshold must be in (0, 1), got " + std::to_string(threshold)};
  if (dilate_px < 0 || erode_px < 0 || dilate_px > 200 || erode_px > 200)
    return {Code::kInvalidArgument, "silhouette dilate/erode radii must be in [0, 200] pixels"};
  if (min_blob_px < 0) return {Code::kInvalidArgument, "silhouette min_blob_px must be >= 0"};
  return Status::Ok();
}

std::size_t Mask::Count() const {
  return static_cast<std::size_t>(std::count(data.begin(), data.end(), std::uint8_t{1}));
}

Mask ExtractSilhouette(const RgbImage& img, const SilhouetteOptions& o) {
  const cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.data.data()));
  std::vector<cv::Mat> ch;
  cv::split(rgb, ch);
  cv::Mat bright = cv::max(cv::max(ch[0], ch[1]), ch[2]);
  cv::Mat fg;
  cv::threshold(bright, fg, o.threshold * 255.0, 255, cv::THRESH_BINARY);
  // Drop specks before the closing, which would otherwise join them to the object.
  DropSmallBlobs(fg, o.min_blob_px);
  if (o.dilate_px > 0) cv::dilate(fg, fg, Disc(o.dilate_px));
  if (o.erode_px > 0) cv::erode(fg, fg, Disc(o.erode_px));
  return MaskFromMat(fg);
}

std::vector<float> SignedDistance(const Mask& m) {
  const cv::Mat fg(m.height, m.width, CV_8U, const_cast<std::uint8_t*>(m.data.data()));
  cv::Mat bg = (fg == 0);
  cv::Mat obj = (fg != 0);
  cv::Mat d_out, d_in;  // to the nearest object / background pixel centre
  cv::distanceTransform(bg, d_out, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(obj, d_in, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  std::vector<float> sd(m.data.size());
  const bool empty = cv::countNonZero(obj) == 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * m.width + x;
      if (m.data[i])
        sd[i] = 0.5f - d_in.at<float>(y, x);
      else
        sd[i] = empty ? 1e6f : d_out.at<float>(y, x) - 0.5f;
    }
  return sd;
}

double MaskIoU(const Mask& a, const Mask& b) {
  if (a.width != b.width || a.height != b.height) throw Error("MaskIoU: masks of different sizes");
  std::size_t inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    inter += a.data[i] && b.data[i];
    uni += a.data[i] || b.data[i];
  }
  return uni == 0 ? 1.0 : static_cast<double>(inter) / static_cast<double>(uni);
}

}  // namespace er
