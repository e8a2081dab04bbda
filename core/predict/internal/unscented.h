// Scaled unscented transform constants (Julier 2002; van der Merwe 2004, section 3.5.1).
//
// For n state dimensions, lambda = alpha^2 (n + kappa) - n. The 2n + 1 sigma points are x and
// x +- gamma L_i, gamma = sqrt(n + lambda), L_i the columns of a Cholesky factor of P. The
// centre weighs mean0 in the mean and cov0 in the covariance, every other point `other` in
// both. mean0 + 2n other = 1 and 2n other gamma^2 = 1, so the points reproduce x and P exactly.
#pragma once

#include <cmath>

namespace skel::predict::internal {

struct UnscentedWeights {
  double gamma = 0.0;
  double mean0 = 0.0;
  double cov0 = 0.0;
  double other = 0.0;
};

inline UnscentedWeights ComputeUnscentedWeights(int n, double alpha, double beta, double kappa) {
  const double n_plus_lambda = alpha * alpha * (n + kappa);
  UnscentedWeights w;
  w.gamma = std::sqrt(n_plus_lambda);
  w.mean0 = (n_plus_lambda - n) / n_plus_lambda;
  w.cov0 = w.mean0 + 1.0 - alpha * alpha + beta;
  w.other = 0.5 / n_plus_lambda;
  return w;
}

}  // namespace skel::predict::internal
