#pragma once
// Nelder-Mead simplex maximisation (written here: no optimisation library is among the
// project's dependencies, and the method is 60 lines).
#include <functional>

#include <Eigen/Core>

namespace er {

struct NelderMeadResult {
  Eigen::VectorXd x;
  double value = 0;
  int evaluations = 0;
};

// Maximises f from x0 with an initial simplex of axis steps `step`; stops after max_evals or
// when the simplex's values span less than f_tol and its size falls below x_tol.
NelderMeadResult NelderMeadMaximise(const std::function<double(const Eigen::VectorXd&)>& f,
                                    const Eigen::VectorXd& x0, double step, int max_evals,
                                    double x_tol, double f_tol);

}  // namespace er
