#include "core/predict/internal/chi_square.h"

#include <cassert>
#include <cmath>
#include <numbers>

namespace skel::predict::internal {

double ChiSquareUpperTail(double x, int dof) {
  assert(dof >= 1 && dof <= 64);
  if (!(x > 0.0)) return 1.0;
  const double y = 0.5 * x;
  const double e = std::exp(-y);
  double a = 0.0;     // the current shape parameter
  double q = 0.0;     // Q(a, y)
  double term = 0.0;  // y^a e^-y / Gamma(a + 1)
  if (dof % 2 == 1) {
    a = 0.5;
    q = std::erfc(std::sqrt(y));
    term = 2.0 * std::sqrt(y / std::numbers::pi) * e;  // Gamma(3/2) = sqrt(pi) / 2
  } else {
    a = 1.0;
    q = e;
    term = y * e;  // Gamma(2) = 1
  }
  const double target = 0.5 * dof;
  while (a < target - 0.25) {
    q += term;
    a += 1.0;
    term *= y / a;
  }
  return q < 1.0 ? q : 1.0;
}

double ChiSquareQuantile(double probability, int dof) {
  assert(probability > 0.0 && probability < 1.0);
  const double tail = 1.0 - probability;
  double lo = 0.0;
  double hi = static_cast<double>(dof) + 10.0;
  while (ChiSquareUpperTail(hi, dof) > tail) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (ChiSquareUpperTail(mid, dof) > tail) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace skel::predict::internal
