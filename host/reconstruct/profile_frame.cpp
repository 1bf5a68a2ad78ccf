#include "host/reconstruct/profile_frame.h"

#include <algorithm>

#include "common/stripe_peak.h"

namespace er {

namespace {
constexpr const char* kRangeFormat = "PLY";
}  // namespace

bool IsProfileFrame(const FrameTag& t) {
  return t.pixel_format == kRangeFormat && t.width >= 1 && t.width <= kMaxStripePeaks && !t.laser.empty();
}

LaserProfile ProfileFromScan(const RangeScan& scan, double angle_deg, int laser) {
  LaserProfile p;
  p.angle_deg = angle_deg;
  p.laser = laser;
  for (std::size_t i = 0; i < scan.valid.size(); ++i) {
    if (!scan.valid[i]) continue;
    p.points_cam.push_back(scan.points[i].cast<double>());
    p.intensity.push_back(i < scan.reflectance.size() ? scan.reflectance[i] : 0.0f);
  }
  return p;
}

Status ProfilePlacement(const Dataset& d, Pose3& cam_from_table) {
  const std::string where = d.dir + "/calibration.json: $.scanner.scanner_from_table";
  if (!d.calibration.contains("scanner") || !d.calibration["scanner"].contains("scanner_from_table"))
    return {Code::kInvalidArgument, where + " is missing: line-laser profiles are placed by the calibration"};
  return PoseFromJson(d.calibration["scanner"]["scanner_from_table"], cam_from_table, where);
}

std::vector<LaserProfile> ReadProfileFrames(const Dataset& d, const std::vector<const FrameTag*>& frames,
                                            std::vector<std::string>& lasers) {
  std::vector<LaserProfile> out;
  for (const FrameTag* t : frames) {
    auto it = std::find(lasers.begin(), lasers.end(), t->laser);
    if (it == lasers.end()) it = lasers.insert(lasers.end(), t->laser);
    out.push_back(ReadProfileFrame(d, *t, static_cast<int>(it - lasers.begin())));
  }
  return out;
}

LaserProfile ReadProfileFrame(const Dataset& d, const FrameTag& t, int laser) {
  const std::string path = d.PathOf(t);
  RangeScan scan;
  ThrowIfError(ReadRangeScanPly(path, scan));
  if (scan.cols < 1 || scan.cols > kMaxStripePeaks)
    throw Error(path + ": a line-laser profile has 1 to " + std::to_string(kMaxStripePeaks) +
                    " columns (stripe peaks per image row), this scan has " + std::to_string(scan.cols),
                Code::kInvalidArgument);
  return ProfileFromScan(scan, t.measured_angle_deg, laser);
}

}  // namespace er
