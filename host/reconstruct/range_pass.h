#pragma once
// The shapes a capture's range pass comes in, and how reconstruct turns each into a mesh. One
// implementation per shape, each in its own file, each one row of range_pass.cpp's table:
//   grid        organised range scans (a laser range finder, the paper's case; imports): per-scan
//               grid normals, registration from the tags' angles (grid_range_pass.cpp)
//   line-laser  one profile per table stop and laser (profile_frame.h): one cloud placed by the
//               calibration, no registration (line_laser_range_pass.cpp)
// Both end in the one surface path (surface.h). A kind is picked from the range frames'
// pixel_format, once, here; nothing downstream asks which kind ran.
#include <string>

#include <nlohmann/json.hpp>

#include "common/dataset.h"
#include "host/reconstruct/reconstruct.h"

namespace er {

struct RangePassOutput {
  ReconstructResult result;     // mesh and poses in the dataset's world frame
  nlohmann::json registration;  // registration.json
  nlohmann::json report;        // reconstruct.json (the --json report), "range_pass" included
  // The mesh is in the rig's world: table frame at angle 0, the table top at z = 0.
  bool world_is_table = false;
};

class RangePassKind {
 public:
  virtual ~RangePassKind() = default;
  virtual const char* Name() const = 0;
  // Whether this kind reads range frames of this pixel format (FrameTag::pixel_format).
  virtual bool Reads(const std::string& pixel_format) const = 0;
  // Reads the range frames, fits `options` to the dataset (scanner model, calibration, floor)
  // and reconstructs. Throws er::Error naming the file or field that is bad.
  virtual RangePassOutput Reconstruct(const Dataset& dataset,
                                      ReconstructOptions& options) const = 0;
};

// The kind that reads the dataset's range frames. Throws er::Error when there are none, when
// no kind reads their format, or when they mix kinds.
const RangePassKind& RangePassKindOf(const Dataset& dataset);

// out_dir/registration.json, out_dir/mesh.ply and out_dir/reconstruct.json (atomically;
// creates out_dir).
void WriteRangePassOutput(const std::string& out_dir, const RangePassOutput& output);

}  // namespace er
