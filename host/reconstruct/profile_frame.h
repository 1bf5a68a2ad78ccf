#pragma once
// A line-laser profile as the firmware records it (common/range_scan.h): a range frame of
// pixel_format "PLY" whose scan has a column per stripe peak kept in a row (an entry per image
// row and peak, valid where the row had that peak; range_scanner.peaks_per_line), in the scanner frame (a line-laser rig's scanner frame is its camera's), with
// the stripe's on-minus-off difference as reflectance; the tag names the laser (FrameTag::laser)
// and the stop's angles.
#include <string>
#include <vector>

#include "common/dataset.h"
#include "common/geometry.h"
#include "common/range_scan.h"
#include "host/reconstruct/laser_profile.h"

namespace er {

// Whether a range frame's tag is a line-laser profile's (1 to kMaxStripePeaks columns, a laser named).
bool IsProfileFrame(const FrameTag& tag);
// The profile from its scan; `laser` is the laser's index in the pass.
LaserProfile ProfileFromScan(const RangeScan& scan, double angle_deg, int laser);
// The pose that places a line-laser pass's profiles: the capture calibration's
// $.scanner.scanner_from_table (a line-laser rig's scanner frame is its camera's).
Status ProfilePlacement(const Dataset& dataset, Pose3& cam_from_table);
// The frames' profiles in the given order; each laser's index is its place in `lasers`, which
// lists the lasers in the order they are first seen.
std::vector<LaserProfile> ReadProfileFrames(const Dataset& dataset, const std::vector<const FrameTag*>& frames,
                                            std::vector<std::string>& lasers);
// Reads the frame's file. Throws er::Error naming the file when it cannot be read or is not a
// profile's scan.
LaserProfile ReadProfileFrame(const Dataset& dataset, const FrameTag& tag, int laser);

}  // namespace er
