// The line-laser kind of range pass: profiles placed by the calibration's cam_from_table
// (reconstruct.h ReconstructProfiles), the mesh in the rig's world.

#include "common/log.h"
#include "host/reconstruct/profile_frame.h"
#include "host/reconstruct/range_pass.h"

namespace er {
namespace {

class LineLaserPass final : public RangePassKind {
 public:
  const char* Name() const override { return "line-laser"; }
  bool Reads(const FrameTag& t) const override { return IsProfileFrame(t); }

  RangePassOutput Reconstruct(const Dataset& d, ReconstructOptions& o) const override {
    // The profiles are in the scanner frame, placed by scanner_from_table (a line-laser rig's
    // scanner frame is its camera's, so the normals face the camera that saw each point).
    Pose3 cam_from_table;
    ThrowIfError(ProfilePlacement(d, cam_from_table));
    std::vector<std::string> lasers;  // index = the laser's index in the pass, first seen first
    const std::vector<LaserProfile> profiles = ReadProfileFrames(d, d.Frames(Pass::kRange), lasers);
    Log("reconstruct")->info("{} line-laser profiles read", profiles.size());
    RangePassOutput out;
    out.world_is_table = true;
    out.result = ReconstructProfiles(profiles, cam_from_table, o);
    out.registration = {
        {"world", "table"},
        {"world_note", "the rig's world: the table frame at angle 0; every profile placed by "
                       "the calibration's cam_from_table and its tag's table angle"},
        {"cam_from_table", PoseToJson(cam_from_table)},
        {"profiles", profiles.size()},
        {"lasers", lasers},
        {"scans", nlohmann::json::array()}};
    out.report = ReconstructReportJson({}, out.result);
    out.report["range_pass"] = Name();
    out.report["world"] = "table";
    out.report["profiles"] = profiles.size();
    out.report["cloud_points"] = out.result.scan_points.empty() ? 0 : out.result.scan_points[0];
    nlohmann::json agree = nlohmann::json::array();
    for (const LaserPairAgreement& a : out.result.laser_agreement)
      agree.push_back({{"lasers", {lasers[a.laser_a], lasers[a.laser_b]}},
                       {"points", a.points},
                       {"median_mm", a.median * 1e3},
                       {"p95_mm", a.p95 * 1e3}});
    out.report["lasers_agree"] = agree;
    return out;
  }
};

}  // namespace

const RangePassKind& LineLaserRangePass() {
  static const LineLaserPass kind;
  return kind;
}

}  // namespace er
