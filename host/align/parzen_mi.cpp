#include "host/align/parzen_mi.h"

#include <cmath>

namespace er {

double ParzenMutualInformation(const MiSample& a, const MiSample& b, const ParzenKernel& kernel,
                               Eigen::VectorXd* grad) {
  const int na = a.size(), nb = b.size();
  const int du = a.du, dv = a.dv, np = a.params;
  if (na == 0 || nb == 0) {
    if (grad) grad->setZero(np);
    return 0;
  }
  std::vector<float> iu(kernel.inv_var_u.begin(), kernel.inv_var_u.end());
  std::vector<float> iv(kernel.inv_var_v.begin(), kernel.inv_var_v.end());
  std::vector<float> gu(na), gv(na);
  // Per-pair coefficients folded into per-point sums: sum_j c_ij (dv_i - dv_j) =
  // dv_i * S_i - sum_j c_ij dv_j, so the gradient costs O(N_A N_B) plus O(N params).
  std::vector<double> s_b, r_a;
  if (grad) {
    s_b.assign(static_cast<std::size_t>(nb) * dv, 0.0);
    r_a.assign(static_cast<std::size_t>(na) * dv, 0.0);
  }
  double mi = 0;
  float last_du2 = -1.0f, last_gu = 0.0f;
  for (int i = 0; i < nb; ++i) {
    const float* ui = b.u.data() + static_cast<std::size_t>(i) * du;
    const float* vi = b.v.data() + static_cast<std::size_t>(i) * dv;
    double su = 0, sv = 0, suv = 0;
    for (int j = 0; j < na; ++j) {
      const float* uj = a.u.data() + static_cast<std::size_t>(j) * du;
      const float* vj = a.v.data() + static_cast<std::size_t>(j) * dv;
      float du2 = 0, dv2 = 0;
      for (int d = 0; d < du; ++d) {
        const float e = ui[d] - uj[d];
        du2 += e * e * iu[d];
      }
      for (int d = 0; d < dv; ++d) {
        const float e = vi[d] - vj[d];
        dv2 += e * e * iv[d];
      }
      // Exact shortcuts for repeated u distances (the silhouette term's 0/1 labels give only two):
      // the exp was most of that term's cost.
      if (du2 == 0.0f) {
        gu[j] = 1.0f;
      } else {
        if (du2 != last_du2) last_du2 = du2, last_gu = std::exp(-0.5f * du2);
        gu[j] = last_gu;
      }
      gv[j] = std::exp(-0.5f * dv2);
      su += gu[j];
      sv += gv[j];
      suv += static_cast<double>(gu[j]) * gv[j];
    }
    // Kernel normalisations cancel in h(u) + h(v) - h(u,v) because |psi_uv| = |psi_uu||psi_vv|.
    constexpr double kTiny = 1e-300;
    mi += std::log((na * suv + kTiny) / (su * sv + kTiny));
    if (!grad) continue;
    const double inv_sv = sv > 0 ? 1.0 / sv : 0.0, inv_suv = suv > 0 ? 1.0 / suv : 0.0;
    for (int j = 0; j < na; ++j) {
      // (W_v - W_uv): Eq. 6's weights.
      const double w = gv[j] * inv_sv - static_cast<double>(gu[j]) * gv[j] * inv_suv;
      if (w == 0) continue;
      const float* vj = a.v.data() + static_cast<std::size_t>(j) * dv;
      for (int d = 0; d < dv; ++d) {
        const double c = (vi[d] - vj[d]) * iv[d] * w;
        s_b[static_cast<std::size_t>(i) * dv + d] += c;
        r_a[static_cast<std::size_t>(j) * dv + d] += c;
      }
    }
  }
  mi /= nb;
  if (grad) {
    grad->setZero(np);
    for (int i = 0; i < nb; ++i)
      for (int d = 0; d < dv; ++d) {
        const double s = s_b[static_cast<std::size_t>(i) * dv + d];
        const float* row = b.dv_dp.data() + (static_cast<std::size_t>(i) * dv + d) * np;
        for (int k = 0; k < np; ++k) (*grad)[k] += s * row[k];
      }
    for (int j = 0; j < na; ++j)
      for (int d = 0; d < dv; ++d) {
        const double r = r_a[static_cast<std::size_t>(j) * dv + d];
        const float* row = a.dv_dp.data() + (static_cast<std::size_t>(j) * dv + d) * np;
        for (int k = 0; k < np; ++k) (*grad)[k] -= r * row[k];
      }
    *grad /= nb;
  }
  return mi;
}

}  // namespace er
