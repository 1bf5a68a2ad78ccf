#pragma once
// Colour frames as a flat, neutral camera would have taken them: each code through the
// capture's calibrated photometry (common/photometry.h) to linear light, divided by the
// channel's white balance and the pixel's relative illumination, and encoded as sRGB again,
// the encoding every stage after capture reads.
#include <string>

#include "common/dataset.h"
#include "common/image_io.h"
#include "common/photometry.h"

namespace er {

// The capture's photometry: calibration.json's $.photometry (its own, or under a top-level
// "calibration"); the identity when it has none (imported data, an uncalibrated rig).
Status DatasetPhotometry(const Dataset& d, Photometry& out);
// The same from a capture folder's calibration.json alone (the identity when the folder has none).
Status FolderPhotometry(const std::string& dir, Photometry& out);

// Corrects `img` in place; the identity leaves it as it is. Values past white clip at 255.
// kInvalidArgument when the photometry's vignetting was measured on another image size.
Status CorrectFrame(const Photometry& p, RgbImage& img);

}  // namespace er
