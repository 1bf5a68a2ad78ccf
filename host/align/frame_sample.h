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
  // The frame's light in the world frame when the calibration records it (light_model.h); the
  // options say what is made of it (light_shadows, light_shading).
  const Vec3* light = nullptr;
};

// The light whose cast shadows the sample leaves out, or null.
inline const Vec3* ShadowLight(const FrameView& v, const AlignOptions& o) {
  return o.light_shadows ? v.light : nullptr;
}
// What FrameView::light takes: the light when the options (already resolved by WithLight) use it.
inline const Vec3* UsedLight(const AlignOptions& o, const Vec3* light) {
  return o.light_shadows || o.light_shading ? light : nullptr;
}
// `o` with the light's uses turned off when the frame has no known light.
AlignOptions WithLight(const AlignOptions& o, bool light_known);

// dp_cam/dtheta (3 x params) of a point; p_world and p_cam given.
using PointJacobian =
    std::function<void(const Vec3& p_world, const Vec3& p_cam, Eigen::Matrix<double, 3, Eigen::Dynamic>& j)>;

// The model properties' dimensions; the light's shading counts only when the light is known.
int ModelDims(const AlignOptions& o, bool light_known = false);

// Appends v (the image at the projection of p_cam) and, with `jac`, dv/dtheta for one point:
// the image side every sample shares. `dp` is scratch of 3 x max(params, 1).
void AppendImageProperty(const AlignImage& image, const Intrinsics& k, const Vec3& p_world, const Vec3& p_cam,
                         int params, const PointJacobian* jac, Eigen::Matrix<double, 3, Eigen::Dynamic>& dp,
                         MiSample& out);

// Fills `out` for the points `idx` at `cam_from_world`; dv_dp only when `jac` is given.
void BuildSample(const FrameView& view, const std::vector<int>& idx, const Pose3& cam_from_world,
                 const AlignOptions& o, int params, const PointJacobian* jac, MiSample& out);

// Standard deviation of x[i * stride + at] over m samples (0 when there are none).
double SpreadOf(const std::vector<float>& x, int stride, int at, int m);

// Standard deviation of each image channel over `n` visible points at the pose (at the image's
// current smoothing); a floor keeps a flat image from collapsing the kernel.
// `shading_std` (when given) receives the predicted shading's standard deviation there.
std::vector<double> ImageSpread(const FrameView& view, const Pose3& cam_from_world, const AlignOptions& o,
                                int n, std::mt19937_64& rng, double* shading_std = nullptr);

// `shading_std`: the predicted shading's spread when the sample carries it (null: it does not).
ParzenKernel MakeKernel(const SurfacePool& pool, const AlignOptions& o, const std::vector<double>& v_std,
                        const double* shading_std = nullptr);
// ImageSpread and MakeKernel for the view's sample (with the light's shading when it has it).
ParzenKernel ViewKernel(const FrameView& view, const Pose3& cam_from_world, const AlignOptions& o, int n,
                        std::mt19937_64& rng);

}  // namespace er
