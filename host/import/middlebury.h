#pragma once
// `etex import middlebury DIR --out DATASET`: a Middlebury multi-view stereo folder (images plus
// *_par.txt cameras) as a dataset folder with the given calibration as its reference poses.
#include <string>

namespace er {

void ImportMiddlebury(const std::string& dir, const std::string& out);

}  // namespace er
