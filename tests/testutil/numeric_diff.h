// SPDX-License-Identifier: MIT
// Numeric differentiation and figure printing for tests (header only, no
// Ceres): the reference against which Jet derivatives are checked.
#pragma once

#include <Eigen/Core>
#include <cstdio>
#include <string>

namespace irtrack::testutil {

// Jacobian of f: R^n -> R^m at x by the five-point central stencil
//   f'(x) ~ [f(x-2h) - 8 f(x-h) + 8 f(x+h) - f(x+2h)] / (12 h),
// truncation error O(h^4 f^(5)), rounding error ~ eps |f| / h. `step` holds
// one h per input (pick it from the input's scale). F maps an
// Eigen::VectorXd to an Eigen::VectorXd.
template <typename F>
Eigen::MatrixXd NumericJacobian(const F& f, const Eigen::VectorXd& x, const Eigen::VectorXd& step) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd jacobian(f0.size(), x.size());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    auto at = [&](double k) {
      Eigen::VectorXd xk = x;
      xk[j] += k * step[j];
      return Eigen::VectorXd(f(xk));
    };
    jacobian.col(j) = (at(-2.0) - 8.0 * at(-1.0) + 8.0 * at(1.0) - at(2.0)) / (12.0 * step[j]);
  }
  return jacobian;
}

// Max over entries of |a - b| / (|b|_max + floor): a relative error scaled by
// the largest entry of the reference, so tiny entries do not dominate.
inline double MaxRelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                               double floor = 0.0) {
  return (a - b).cwiseAbs().maxCoeff() / (b.cwiseAbs().maxCoeff() + floor);
}

// Prints a measured figure so that the test log carries it (the report
// quotes these lines): "[  FIGURE  ] name = value unit".
inline void PrintFigure(const std::string& name, double value, const std::string& unit = "") {
  std::printf("[  FIGURE  ] %s = %.6g %s\n", name.c_str(), value, unit.c_str());
  std::fflush(stdout);
}

}  // namespace irtrack::testutil
