#pragma once
// Aligning one colour image to the model: EMMA (Parzen windows, stochastic gradient ascent,
// the paper's loop) or the histogram + Nelder-Mead ablation, both coarse to fine.
#include <cstdint>

#include "common/geometry.h"
#include "host/align/align_image.h"
#include "host/align/align_options.h"
#include "host/align/parzen_mi.h"
#include "host/align/surface_pool.h"

namespace er {

struct AlignResult {
  Pose3 cam_from_world = Pose3::Identity();
  double mi_before = 0;   // nats, the chosen estimator at the finest smoothing, fixed sample
  double mi_after = 0;
  int iterations = 0;     // gradient steps (parzen) or MI evaluations (histogram)
  double seconds = 0;
  bool converged = false; // the last level stopped on its convergence test, not its budget
};

// Visible model points at the pose, out of `tries` drawn (the "does the image see it" test).
int CountVisible(const SurfacePool& pool, const Pose3& cam_from_world, const Intrinsics& k,
                 const AlignOptions& o, int tries, std::uint64_t seed);

// The mutual information reported before and after: the estimator of `o` on a fixed sample
// (seeded) at the finest smoothing. Leaves the image at that smoothing.
// `light`: the frame's light in the world frame when known (see FrameView::light).
double ReportMutualInformation(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                               const Pose3& cam_from_world, const AlignOptions& o, std::uint64_t seed,
                               const ParzenKernel& kernel, const Vec3* light = nullptr);
// The kernel used for reporting: widths from the spread at this pose, finest smoothing.
ParzenKernel ReportKernel(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                          const Pose3& cam_from_world, const AlignOptions& o, std::uint64_t seed,
                          const Vec3* light = nullptr);

// Runs the chosen estimator's search from `initial`. Throws er::Error when the pose stops being
// finite. `light_world`: the frame's light when the calibration records it (the options' light
// uses apply only then; the histogram estimator ignores it).
AlignResult AlignFrame(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                       const Pose3& initial, const AlignOptions& o, std::uint64_t seed,
                       const Vec3* light_world = nullptr);

// The two searches (AlignFrame picks one); the MI fields are left to the caller.
AlignResult AlignFrameParzen(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                             const Pose3& initial, const AlignOptions& o, std::uint64_t seed,
                             const Vec3* light_world = nullptr);
AlignResult AlignFrameHistogram(const SurfacePool& pool, AlignImage& image, const Intrinsics& k,
                                const Pose3& initial, const AlignOptions& o, std::uint64_t seed);

bool PoseFinite(const Pose3& p);

}  // namespace er
