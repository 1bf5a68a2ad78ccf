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
  bool Reads(const std::string& f) const override { return f == kProfileFrameFormat; }

  RangePassOutput Reconstruct(const Dataset& d, ReconstructOptions& o) const override {
    const std::string where = d.dir + "/calibration.json: $.camera.cam_from_table";
    if (!d.calibration.contains("camera") || !d.calibration["camera"].contains("cam_from_table"))
      throw Error(where + " is missing: line-laser profiles are placed by the calibration",
                  Code::kInvalidArgument);
    Pose3 cam_from_table;
    ThrowIfError(PoseFromJson(d.calibration["camera"]["cam_from_table"], cam_from_table, where));
    std::vector<LaserProfile> profiles;
    std::vector<std::string> files;
    for (const FrameTag* t : d.Frames(Pass::kRange)) {
      profiles.push_back(ReadProfileFrame(d, *t));
      files.push_back(FrameFileName(*t));
    }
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
        {"scans", nlohmann::json::array()}};
    out.report = ReconstructReportJson({}, out.result);
    out.report["range_pass"] = Name();
    out.report["world"] = "table";
    out.report["profiles"] = profiles.size();
    out.report["cloud_points"] = out.result.scan_points.empty() ? 0 : out.result.scan_points[0];
    return out;
  }
};

}  // namespace

const RangePassKind& LineLaserRangePass() {
  static const LineLaserPass kind;
  return kind;
}

}  // namespace er
