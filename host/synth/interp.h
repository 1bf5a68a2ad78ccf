#pragma once
// Interpolation in eigenspace (the paper's section 4.2): a cell's coefficient rows G are samples
// of a curve g(angle) over the table angle of its poses; an unseen angle's row is read off that
// curve (per eigenvector, independently) and synthesised as R = g V^T + mean. Angles are
// periodic over 360 degrees. At a captured angle the captured row itself is returned (the very
// floats of G), so synthesis there is bit-identical to synthesis of the captured pose.
//
// Also the camera at any table angle: the camera is fixed to the table base, so cam_from_table =
// cam_from_world(p) * TableFromWorld(angle_p)^-1 is one pose for every p (up to alignment
// noise), and cam_from_world(angle) = cam_from_table * TableFromWorld(angle).
#include <cstddef>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/status.h"
#include "host/synth/render_view.h"
#include "host/synth/synth_model.h"

namespace er {

enum class InterpMethod {
  kLinear,  // between the two bracketing visible poses
  kCubic,   // Catmull-Rom (cubic Hermite, tangents from the neighbours, non-uniform spacing)
};
// "linear" | "cubic"; throws er::Error (kInvalidArgument) otherwise.
InterpMethod ParseInterpMethod(const std::string& name);
const char* InterpMethodName(InterpMethod m);

struct InterpOptions {
  // Curve through a cell's G rows.
  InterpMethod method = InterpMethod::kCubic;
  // A cell whose bracketing visible poses are farther apart than this (degrees) has no row at
  // the angle: the nearest pose's row stands in, flagged approximate. 0 = 2.5 x the capture's
  // angle step (CaptureAngleStep).
  double max_gap_deg = 0;
  // Poses closer than this to the angle (degrees) count as "the same angle": their row is
  // returned as stored. Angles in a pose table are measured values, so exact equality is too
  // strict for a caller who asks for "6 degrees" and the table says 6.0000000001.
  double same_angle_deg = 1e-6;

  Status Check() const;
};

// Angle in [0, 360).
double WrapDeg(double deg);
// Signed shortest turn from a to b, in (-180, 180].
double DeltaDeg(double a, double b);

// The capture's angle step (degrees) for one light (-1: every pose of the model): the median
// gap between neighbouring distinct table angles of its poses. 0 when there is one angle only.
double CaptureAngleStep(const SynthModel& m, int light_id = -1);

// Index in the model's pose table of the pose of `light_id` (-1: any light) whose table angle
// is within `tolerance_deg` of `deg`, or SIZE_MAX when none is.
std::size_t CapturedPoseAt(const SynthModel& m, double deg, int light_id = -1,
                           double tolerance_deg = 1e-6);

class InterpolatedCoefficients final : public CoefficientSource {
 public:
  // `light_id` (-1: the model's only / first light) picks the poses the default max gap is
  // measured on. Throws er::Error on NaN / infinite angle or bad options.
  InterpolatedCoefficients(const SynthModel& m, double angle_deg, InterpMethod method,
                           int light_id = -1);
  InterpolatedCoefficients(const SynthModel& m, double angle_deg, const InterpOptions& options,
                           int light_id = -1);

  // Row(m, c, ...) must be called with the model given to the constructor. approximate is true
  // when the cell's bracketing poses are farther apart than the max gap (nearest row instead).
  bool Row(const SynthModel& m, std::size_t cell, std::vector<float>& g, bool& approximate) const override;

  double angle_deg() const { return angle_; }
  double max_gap_deg() const { return max_gap_; }

 private:
  double angle_;  // wrapped to [0, 360)
  InterpOptions options_;
  double max_gap_;  // resolved (never 0 unless the capture has one angle)
};

// How the camera pose at an arbitrary angle is derived from the pose table.
enum class CamPoseMode {
  // cam_from_table interpolated between the two bracketing poses (rotation slerp, translation
  // linear): exact at captured angles, continuous between them, and only the two neighbours'
  // alignment errors enter. The default.
  kBracketing,
  // cam_from_table of the pose nearest in angle: exact at captured angles, jumps halfway.
  kNearest,
  // cam_from_table averaged over every pose of the light (quaternion mean): smooths alignment
  // noise, but not exact at a captured angle whose pose carries noise.
  kMean,
};

// cam_from_world and intrinsics (of the nearest pose) at `angle_deg` from the poses of
// `light_id` (-1: every pose). Throws er::Error on NaN or an empty pose table.
Pose3 CamFromWorldAtAngle(const SynthModel& m, double angle_deg, int light_id = -1,
                          CamPoseMode mode = CamPoseMode::kBracketing);
Intrinsics IntrinsicsAtAngle(const SynthModel& m, double angle_deg, int light_id = -1);

}  // namespace er
