#pragma once
// The picture calibration.json comes with: views with their detected corners (green) and each
// corner's reprojection error as a red line magnified `gain` times, in a mosaic.
#include <vector>

#include <opencv2/core.hpp>

#include "host/calibrate/intrinsics_calibration.h"

namespace er {

// `images[v]` (8-bit grey or BGR) is the image of r's view v. Up to `max_views` views: the one
// with the largest RMS, then views spread over the set; each scaled to at most `tile_width` wide.
cv::Mat ResidualPicture(const std::vector<cv::Mat>& images, const std::vector<CalibrationView>& views,
                        const IntrinsicsResult& r, double gain = 50.0, int max_views = 4, int tile_width = 960);

}  // namespace er
