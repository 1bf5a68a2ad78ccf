#pragma once
// Image-based baselines for held-out poses: the mesh seen from the wanted pose, each visible
// surface point textured from captured images by projecting it into them (no eigenspace at
// all). A point counts as seen by a source image when it faces that camera, projects inside it,
// and the ray from the camera centre reaches it unoccluded (ray casting).
#include <vector>

#include "common/geometry.h"
#include "common/image_io.h"
#include "common/raycast/ray_caster.h"
#include "common/mesh.h"
#include "host/synth/render_view.h"

namespace er {

struct SourceView {
  const RgbImage* image = nullptr;
  Pose3 cam_from_world = Pose3::Identity();
  Intrinsics intrinsics;
  double weight = 1.0;  // blend weight (normalised over the views that see a point)
};

struct ReprojectOptions {
  // The first `blend` views of the list are blended by weight where they see the point; where
  // none of them does, the first later view that sees it is used alone (so occlusions of the
  // nearest view fall back to the next nearest instead of leaving holes).
  int blend = 1;
  // Worker threads; 0 = hardware concurrency.
  int threads = 0;
};

// Renders the target view. Pixels the mesh does not cover are background (alpha 0); covered
// pixels no source sees are black with source kPixelNoCell, a fallback view's are
// kPixelApproxRow, the blended ones kPixelOwnRow (the same meanings CompareImages counts).
SynthImage ReprojectViews(const TriMesh& mesh, const RayCaster& caster, const Pose3& cam_from_world,
                          const Intrinsics& K, const std::vector<SourceView>& sources,
                          const ReprojectOptions& options = {});

}  // namespace er
