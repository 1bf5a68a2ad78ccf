#pragma once
// Turning visible surface points into the mutual information's sample: u = [reflectance,
// normal in the camera frame], v = the smoothed image at the projection, and dv/dtheta = image
// gradient * projection Jacobian * dp/dtheta.
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "common/geometry.h"
#include "host/align/align_image.h"
#include "host/align/align_options.h"
#include "host/align/parzen_mi.h"
#include "host/align/surface_pool.h"

namespace er {

// One image with its camera: what a sample is read from.
struct FrameView {
  const SurfacePool* pool = nullptr;
  const AlignImage* image = nullptr;
  Intrinsics k;
};

// dp_cam/dtheta (3 x params) of a point; p_world and p_cam given.
using PointJacobian =
    std::function<void(const Vec3& p_world, const Vec3& p_cam, Eigen::Matrix<double, 3, Eigen::Dynamic>& j)>;

int ModelDims(const AlignOptions& o);

// Fills `out` for the points `idx` at `cam_from_world`; dv_dp only when `jac` is given.
void BuildSample(const FrameView& view, const std::vector<int>& idx, const Pose3& cam_from_world,
                 const AlignOptions& o, int params, const PointJacobian* jac, MiSample& out);

// Standard deviation of each image channel over `n` visible points at the pose (at the image's
// current smoothing); a floor keeps a flat image from collapsing the kernel.
std::vector<double> ImageSpread(const FrameView& view, const Pose3& cam_from_world, const AlignOptions& o,
                                int n, std::mt19937_64& rng);

ParzenKernel MakeKernel(const SurfacePool& pool, const AlignOptions& o, const std::vector<double>& v_std);

}  // namespace er
