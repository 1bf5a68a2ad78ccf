#pragma once
// Viola and Wells' Parzen-window estimate of the mutual information I(u, v) = h(u) + h(v) -
// h(u, v) (the paper's Eq. 1, 3-5, 7) and its derivative with respect to the pose parameters
// (Eq. 6). Gaussian kernels with diagonal covariances: psi_uv = DIAG(psi_uu, psi_vv).
#include <vector>

#include <Eigen/Core>

namespace er {

// A sample of points: their model properties u, image properties v and dv/dtheta.
struct MiSample {
  int du = 0, dv = 0, params = 0;
  std::vector<float> u;      // size() * du
  std::vector<float> v;      // size() * dv
  std::vector<float> dv_dp;  // size() * dv * params: for point i, channel c: dv_dp[(i*dv + c)*params + k]

  int size() const { return du > 0 ? static_cast<int>(u.size()) / du : static_cast<int>(v.size()) / (dv ? dv : 1); }
  void Clear() { u.clear(), v.clear(), dv_dp.clear(); }
};

struct ParzenKernel {
  std::vector<double> inv_var_u;  // one per u dimension: 1 / sigma^2
  std::vector<double> inv_var_v;  // one per v channel
};

// The estimate from sample A (density) and sample B (average). With `grad`, also dI/dtheta
// (size = params). The u part of the kernel must not depend on theta for the gradient to be
// exact: the model properties are rotated with the camera only through an isotropic normal
// kernel, under which |n_i - n_j| and so every u kernel value is unchanged.
double ParzenMutualInformation(const MiSample& a, const MiSample& b, const ParzenKernel& kernel,
                               Eigen::VectorXd* grad = nullptr);

}  // namespace er
