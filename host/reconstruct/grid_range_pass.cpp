// The grid kind of range pass: organised range scans (and imported clouds) registered from the
// tags' table angles (dataset_scans.h).
#include <cmath>

#include "common/log.h"
#include "host/reconstruct/dataset_scans.h"
#include "host/reconstruct/profile_frame.h"
#include "host/reconstruct/range_pass.h"

namespace er {
namespace {

// Kept equal to host/import/range_dataset.h (reconstruct does not depend on import).
constexpr const char* kGridFormat = "PLY";
constexpr const char* kMeshFormat = "PLY-MESH";

class GridPass final : public RangePassKind {
 public:
  const char* Name() const override { return "grid"; }
  bool Reads(const FrameTag& t) const override {
    return !IsProfileFrame(t) && (t.pixel_format == kGridFormat || t.pixel_format == kMeshFormat);
  }

  RangePassOutput Reconstruct(const Dataset& d, ReconstructOptions& o) const override {
    auto log = Log("reconstruct");
    DatasetScans scans = LoadDatasetScans(d, o);
    log->info("{} scans read ({:.2f} s); axis from {}", scans.files.size(), scans.seconds,
              scans.axis_source);
    RangePassOutput out;
    ReconstructResult& r = out.result;
    r = ReconstructClouds(scans.clouds, scans.angles_deg, o, scans.seconds);
    ToDatasetWorld(scans, r);
    out.world_is_table = scans.world_from_first.has_value();
    out.registration = DatasetRegistrationJson(scans, r);
    nlohmann::json& report = out.report;
    report = ReconstructReportJson(scans.files, r);
    report["range_pass"] = Name();
    report["world"] = out.registration["world"];
    report["axis_source"] = scans.axis_source;
    report["registration"]["session"] = d.capture.value("session_id", std::string());
    for (std::size_t i = 0; i < report["scans"].size(); ++i) {
      report["scans"][i]["world_from_scan"] = out.registration["scans"][i]["world_from_scan"];
      report["scans"][i]["table_angle_deg"] = scans.angles_deg[i];
    }
    double rms2 = 0;
    for (const auto& p : r.registration.pairs) rms2 += p.rms * p.rms;
    if (!r.registration.pairs.empty())
      report["pairs_rms_m"] = std::sqrt(rms2 / r.registration.pairs.size());
    return out;
  }
};

}  // namespace

const RangePassKind& GridRangePass() {
  static const GridPass kind;
  return kind;
}

}  // namespace er
