#include "core/predict/internal/chi_square.h"

#include <gtest/gtest.h>

#include <cmath>

namespace skel::predict::internal {
namespace {

// Textbook table values (Pearson & Hartley; any statistics table), 4 decimals.
TEST(ChiSquareTest, QuantilesMatchTables) {
  const double p95[] = {3.8415, 5.9915, 7.8147, 9.4877, 11.0705, 12.5916, 14.0671};
  const double p999[] = {10.8276, 13.8155, 16.2662, 18.4668, 20.5150, 22.4577, 24.3219};
  for (int dof = 1; dof <= 7; ++dof) {
    EXPECT_NEAR(ChiSquareQuantile(0.95, dof), p95[dof - 1], 1e-4) << "dof " << dof;
    EXPECT_NEAR(ChiSquareQuantile(0.999, dof), p999[dof - 1], 1e-4) << "dof " << dof;
  }
}

// Two degrees of freedom is the exponential distribution; one is a squared standard normal.
TEST(ChiSquareTest, ClosedForms) {
  for (const double p : {0.5, 0.9, 0.99, 0.9999, 0.999999}) {
    EXPECT_NEAR(ChiSquareQuantile(p, 2), -2.0 * std::log(1.0 - p), 1e-10 * -std::log(1.0 - p));
  }
  for (const double z : {0.5, 1.0, 2.0, 3.0, 3.890591886}) {
    EXPECT_NEAR(ChiSquareUpperTail(z * z, 1), std::erfc(z / std::sqrt(2.0)), 1e-15);
  }
  EXPECT_NEAR(ChiSquareQuantile(0.9999, 1), 3.890591886413 * 3.890591886413, 1e-9);
}

// The upper tail against a Simpson integral of the density, for every dof the filter uses.
TEST(ChiSquareTest, UpperTailMatchesIntegratedDensity) {
  for (int dof = 1; dof <= 7; ++dof) {
    const double k = 0.5 * dof;
    auto density = [&](double x) {
      return std::exp((k - 1.0) * std::log(x) - 0.5 * x - k * std::log(2.0) - std::lgamma(k));
    };
    for (const double x0 : {1.0, 5.0, 15.0, 30.0}) {
      // integral from x0 to x0 + 200 (the rest is below 1e-40).
      const int n = 200000;
      const double h = 200.0 / n;
      double sum = density(x0) + density(x0 + 200.0);
      for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * density(x0 + i * h);
      const double tail = sum * h / 3.0;
      EXPECT_NEAR(ChiSquareUpperTail(x0, dof), tail, 1e-9 * tail) << "dof " << dof << " x " << x0;
    }
  }
}

}  // namespace
}  // namespace skel::predict::internal
