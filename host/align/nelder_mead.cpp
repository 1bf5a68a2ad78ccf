#include "host/align/nelder_mead.h"

#include <algorithm>
#include <numeric>
#include <vector>

namespace er {

NelderMeadResult NelderMeadMaximise(const std::function<double(const Eigen::VectorXd&)>& f,
                                    const Eigen::VectorXd& x0, double step, int max_evals,
                                    double x_tol, double f_tol) {
  const int n = static_cast<int>(x0.size());
  std::vector<Eigen::VectorXd> x(n + 1, x0);
  std::vector<double> fx(n + 1);
  int evals = 0;
  auto eval = [&](const Eigen::VectorXd& p) { ++evals; return -f(p); };  // minimise -f
  for (int i = 0; i < n; ++i) x[i + 1][i] += step;
  for (int i = 0; i <= n; ++i) fx[i] = eval(x[i]);
  std::vector<int> order(n + 1);
  while (evals < max_evals) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return fx[a] < fx[b]; });
    const int best = order[0], worst = order[n], second = order[n - 1];
    double size = 0;
    for (int i = 1; i <= n; ++i) size = std::max(size, (x[order[i]] - x[best]).lpNorm<Eigen::Infinity>());
    if (fx[worst] - fx[best] < f_tol && size < x_tol) break;
    Eigen::VectorXd centroid = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) centroid += x[order[i]];
    centroid /= n;
    const Eigen::VectorXd xr = centroid + (centroid - x[worst]);
    const double fr = eval(xr);
    if (fr < fx[best]) {
      const Eigen::VectorXd xe = centroid + 2.0 * (centroid - x[worst]);
      const double fe = eval(xe);
      if (fe < fr) x[worst] = xe, fx[worst] = fe;
      else x[worst] = xr, fx[worst] = fr;
    } else if (fr < fx[second]) {
      x[worst] = xr, fx[worst] = fr;
    } else {
      const bool outside = fr < fx[worst];
      const Eigen::VectorXd xc = outside ? Eigen::VectorXd(centroid + 0.5 * (xr - centroid))
                                         : Eigen::VectorXd(centroid + 0.5 * (x[worst] - centroid));
      const double fc = eval(xc);
      if (fc < std::min(fr, fx[worst])) {
        x[worst] = xc, fx[worst] = fc;
      } else {  // shrink towards the best
        for (int i = 1; i <= n; ++i) {
          const int k = order[i];
          x[k] = x[best] + 0.5 * (x[k] - x[best]);
          fx[k] = eval(x[k]);
        }
      }
    }
  }
  const int best = static_cast<int>(std::min_element(fx.begin(), fx.end()) - fx.begin());
  return {x[best], -fx[best], evals};
}

}  // namespace er
