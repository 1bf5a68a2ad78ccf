#pragma once
// Object silhouettes against the backdrop: each colour frame against the frame of the empty table
// at the same stop and light (a calibration pass of subject "backdrop", the same stops as the
// colour pass), both through the camera's photometry. A pixel is the object where the frame's
// colour departs from the backdrop's beyond the noise; a pixel that is only darker than the
// backdrop, with its chromaticity, is the object's shadow on the table, not the object
// (brightness and chromaticity distortion: Horprasert, Harwood and Davis, "A statistical approach
// for real-time robust background subtraction and shadow detection", ICCV Frame-Rate Workshop
// 1999). A threshold on brightness alone, as ExtractSilhouette does, needs a black backdrop; a
// real table and room are not black.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/dataset.h"
#include "common/image_io.h"
#include "common/photometry.h"
#include "host/hull/silhouette.h"

namespace er {

struct BackdropOptions {
  // Object where the chromaticity distortion (the distance, in linear light, from the frame's
  // colour to the backdrop's colour scaled to the frame's brightness) exceeds this fraction of
  // that brightness and this much linear light ...
  double min_colour_distortion = 0.06;
  double min_colour_distortion_linear = 0.002;
  // ... or the frame is brighter than the backdrop by this factor and this much linear light.
  double min_brightening = 1.25;
  double min_brightening_linear = 0.02;
  // A pixel darker than the backdrop (its brightness ratio below 1) with its chromaticity is
  // shadow down to this ratio; darker still it is the object. A point lamp's shadow leaves the
  // ambient light alone (a tenth of the lit table on the simulated rig), so the default takes
  // every such pixel as shadow: a dark part of the object differs in colour, not only brightness.
  double min_shadow_ratio = 0.0;
  int close_px = 2;               // closing by a disc of this radius fills pinholes
  int min_blob_px = 200;          // object blobs smaller than this (pixels) are dropped
  Status Check() const;
};

// The silhouette of `frame` against `backdrop` (same size; both already corrected by the
// camera's photometry, common/frame_photometry.h).
Mask BackdropSilhouette(const RgbImage& frame, const RgbImage& backdrop, const BackdropOptions& o);

// The backdrop frames of a calibration capture, by light, for the nearest stop to a table angle.
class BackdropFrames {
 public:
  // Throws er::Error (kNotFound) when the capture has no backdrop frames.
  explicit BackdropFrames(const std::string& capture_dir);
  // The backdrop under `light_id` nearest `table_angle_deg`, corrected by the capture's
  // photometry; throws when that light has none or the nearest is more than `max_deg` away.
  RgbImage Nearest(int light_id, double table_angle_deg, double max_deg = 1.0) const;

 private:
  Dataset capture_;
  Photometry photometry_;
  std::map<int, std::vector<std::pair<double, const FrameTag*>>> by_light_;
};

}  // namespace er
