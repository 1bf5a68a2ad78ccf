#pragma once
// The silhouette term: pairs of points just inside and just outside the model's projected outline,
// labelled 0 (in) and 1 (out), whose mutual information with the image is added to the model
// properties' (AlignOptions::silhouette). On a model whose normals are wrong where it matters, such
// as a visual hull's in every concavity, the normal/intensity MI alone peaks away from the true
// pose; the outline is what such a model gets right, and an image of an object on a dark
// background shows it. The points are 3-D (a rim point moved across the view ray along its
// normal), so they move with the pose like surface points and the gradient is EMMA's.
#include <random>
#include <vector>

#include "common/geometry.h"
#include "host/align/align_image.h"
#include "host/align/align_options.h"
#include "host/align/frame_sample.h"
#include "host/align/parzen_mi.h"
#include "host/align/surface_pool.h"

namespace er {

// Points in the world frame with their labels (0 in, 1 out), in pairs.
struct RimSample {
  std::vector<Vec3> points;
  std::vector<float> labels;
  void Clear() { points.clear(), labels.clear(); }
};

// Appends up to `pairs` pairs at `cam_from_world`, `offset_px` either side of the outline: a pool
// point seen edge-on (|cos| below o.silhouette_rim_facing) whose outer point's ray misses the mesh
// (an outer outline, not one in front of the object) and whose inner point's ray hits it.
void DrawRimPairs(const SurfacePool& pool, const Pose3& cam_from_world, const Intrinsics& k, const AlignOptions& o,
                  double offset_px, int pairs, std::mt19937_64& rng, RimSample& out);

// u = the label, v = `image` at the projection, dv/dtheta as BuildSample's.
void BuildRimSample(const AlignImage& image, const Intrinsics& k, const RimSample& rim, const Pose3& cam_from_world,
                    int params, const PointJacobian* jac, MiSample& out);

// Kernel for the rim sample: a label width that keeps in and out apart, the image width from the
// sample's own spread (o.kernel_v of it).
ParzenKernel RimKernel(const MiSample& s, const AlignOptions& o);

// Reused buffers of the term's samples.
struct RimScratch {
  RimSample a, b;
  MiSample sa, sb;
};

// The kernel a level uses: RimKernel of 2 * `pairs` pairs drawn at the level's start pose.
ParzenKernel RimLevelKernel(const SurfacePool& pool, const AlignImage& image, const Intrinsics& k,
                            const Pose3& cam_from_world, const AlignOptions& o, double offset_px, int pairs,
                            std::mt19937_64& rng, RimScratch& s);

// One step's dMI/dtheta of the term (samples A and B of `pairs` pairs each, redrawn at the pose);
// false (grad untouched) when fewer than 8 pairs could be drawn for either.
bool RimGradient(const SurfacePool& pool, const AlignImage& image, const Intrinsics& k, const Pose3& cam_from_world,
                 const AlignOptions& o, double offset_px, int pairs, int params, const PointJacobian& jac,
                 const ParzenKernel& kernel, std::mt19937_64& rng, RimScratch& s, Eigen::VectorXd& grad);

// The offset (pixels) and the smoothing of the rim's image at a level of smoothing sigma: the
// outline is blurred (unlike AlignImage's sharp silhouette) so that its pull reaches a few sigma.
double RimSmoothing(double sigma_px, const AlignOptions& o);
double RimOffset(double sigma_px, const AlignOptions& o);

}  // namespace er
