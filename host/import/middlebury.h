#pragma once
// `etex import middlebury DIR --out DATASET`: a Middlebury multi-view stereo folder (images plus
// *_par.txt cameras) as a dataset folder with the given calibration as its reference poses.
#include <string>

namespace er {

// The brightest channel (0..1) above which a Middlebury view shows the object rather than the dark
// cloth behind it: the authors' silhouette threshold. Recorded as capture.json $.import.object_level.
inline constexpr double kMiddleburyObjectLevel = 0.19;

void ImportMiddlebury(const std::string& dir, const std::string& out);

}  // namespace er
