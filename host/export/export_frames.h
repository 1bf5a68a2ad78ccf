#pragma once
// What the image exports (colmap, nerf) share: each frame's image copied beside the model under
// the name it is exported as, and the distinct cameras among the frames.
#include <string>
#include <vector>

#include "common/photometry.h"
#include "common/poses.h"

namespace er {

// The frame's exported name: its file's name (colour/000007.png -> 000007.png). Throws er::Error
// when two frames would share one.
std::vector<std::string> ExportedImageNames(const PosesFile& poses);

// Copies DATASET/<frame.file> to DIR/<name> for every frame (DIR is created), through the
// capture's calibrated photometry (FolderPhotometry) unless it is the identity (then as PNG, as the
// other stages see the frames). Throws er::Error naming a missing image.
void CopyFrameImages(const std::string& dataset, const PosesFile& poses, const std::vector<std::string>& names,
                     const std::string& dir, const Photometry& photometry);

// Index into `cameras` of each frame's intrinsics; `cameras` holds each distinct one once, in
// order of first use.
std::vector<std::size_t> DistinctCameras(const PosesFile& poses, std::vector<Intrinsics>& cameras);

}  // namespace er
