#pragma once
// The alignment stage: every colour frame of a capture registered to the model, per frame or
// rig-wide, starting from the tagged table angles and the rig calibration recorded with it.
// Validation happens here, once: the mesh, the calibration, every frame's image and pose.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset.h"
#include "common/mesh.h"
#include "common/photometry.h"
#include "common/poses.h"
#include "common/raycast/ray_caster.h"
#include "host/align/align_image.h"
#include "host/align/align_options.h"
#include "host/align/frame_aligner.h"
#include "host/align/rig_aligner.h"
#include "host/align/surface_pool.h"

namespace er {

// The model ready to align against: checked mesh, its ray caster and the surface pool.
class AlignModel {
 public:
  // Throws er::Error (invalid argument) for an empty mesh, a mesh without reflectance when the
  // options use it, or an invalid mesh; computes normals when the mesh has none.
  AlignModel(TriMesh mesh, const AlignOptions& o, const std::string& name);
  const TriMesh& mesh() const { return mesh_; }
  const SurfacePool& pool() const { return *pool_; }

 private:
  TriMesh mesh_;
  std::unique_ptr<RayCaster> caster_;
  std::unique_ptr<SurfacePool> pool_;
};

// calibration.json's object (the file's own, or under a top-level "calibration" wrapper).
const nlohmann::json& CalibrationRoot(const nlohmann::json& calibration);
// calibration.json's $.camera object, or null.
const nlohmann::json* CameraCalibrationJson(const nlohmann::json& calibration);
// The rig calibration recorded with the capture ($.camera.intrinsics, $.camera.cam_from_table;
// a top-level "calibration" wrapper is accepted too).
void ReadCameraCalibration(const nlohmann::json& calibration, Intrinsics& k, Pose3& cam_from_table);

// One colour frame to align.
struct AlignInput {
  FramePose frame;                 // seq, file, light, tagged angle, initial cam_from_world, intrinsics
  std::shared_ptr<AlignImage> image;
  // The frame's light (table frame) when calibration.json $.lights[] records its light id.
  std::optional<Vec3> light_table;
};

// Loads the colour frames of the capture with their initial poses (calibration * tagged angle).
// Throws for an unreadable image, one whose size differs from the intrinsics, a non-finite pose.
// Colour frame t's image for the aligner through the capture's photometry (DatasetPhotometry),
// refused when its size is not k's; `k_source` names where k came from in that message ("the
// calibration", "its true intrinsics").
std::shared_ptr<AlignImage> LoadAlignImage(const Dataset& ds, const FrameTag& t, const Intrinsics& k,
                                           const Photometry& photometry, const AlignOptions& o, const char* k_source);

std::vector<AlignInput> LoadAlignInputs(const Dataset& ds, const AlignOptions& o);

// Throws er::Error naming the frame when the image does not see the model at its initial pose
// (too few visible model points) or shows nothing where the model projects (flat image).
void CheckSeesModel(const AlignModel& model, const AlignInput& in, const AlignOptions& o);

// Per-frame mode: each frame from its own initial pose (o.threads at once).
std::vector<AlignResult> AlignEachFrame(const AlignModel& model, const std::vector<AlignInput>& in,
                                        const AlignOptions& o);
// Rig mode from a shared cam_from_table and the frames' angles (in[i].frame.table_angle_deg).
RigResult AlignWholeRig(const AlignModel& model, const std::vector<AlignInput>& in, const Pose3& cam_from_table,
                        const AlignOptions& o);

// `o` with what the options leave to the data set filled in: a negative silhouette_level becomes
// the level an imported data set records for its backdrop (capture.json $.import.object_level,
// such as Middlebury's dark cloth), else stays (the background level).
AlignOptions WithDatasetDefaults(const Dataset& ds, const AlignOptions& o);

// The whole stage: inputs from the capture, checks, the chosen mode; the poses file to write
// (per-frame statistics in extra["alignment"]["frames"]). Applies WithDatasetDefaults.
PosesFile AlignDataset(const Dataset& ds, const AlignModel& model, const AlignOptions& o,
                       const std::string& mesh_name);

}  // namespace er
