#pragma once
// What the silhouette makers share on OpenCV's 8-bit masks (255 = object): the disc they close
// with, dropping specks, and the hull's Mask from the result.
#include <opencv2/core.hpp>

#include "host/hull/silhouette.h"

namespace er {

cv::Mat Disc(int radius_px);
// Object blobs (8-connected) smaller than min_px pixels become background.
void DropSmallBlobs(cv::Mat& fg, int min_px);
Mask MaskFromMat(const cv::Mat& fg);

}  // namespace er
