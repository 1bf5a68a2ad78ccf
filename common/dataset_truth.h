#pragma once
// Ground-truth files derived at the end of a simulated session from the rig's truth attachments
// (ground_truth/camera_truth.json, ground_truth/scanner_truth.json), matched to the frames by
// their exact capture_ns:
//   ground_truth/poses.json        PosesFile, one FramePose per colour frame (true angle)
//   ground_truth/table_angles.json {"frames": [{seq, pass, step_index, commanded_deg,
//                                   measured_deg, true_deg}]} for colour, calibration, range
//   ground_truth/range_poses.json  {"scans": [{seq, file, scanner_from_world: [16]}]}
#include <string>

#include "common/status.h"

namespace er {

// Does nothing when neither truth file is present. A frame without a truth entry is logged and
// listed in poses.json's "unmatched_seqs"; a malformed truth file is an error naming it.
Status WriteDerivedGroundTruth(const std::string& capture_dir);

}  // namespace er
