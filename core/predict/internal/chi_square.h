// The chi-square distribution for small integer degrees of freedom, for innovation gating.
//
// The upper tail of chi-square with k degrees of freedom is the regularised upper incomplete
// gamma function Q(k/2, x/2). For half-integer and integer a it follows from the recurrence
// Q(a + 1, y) = Q(a, y) + y^a e^-y / Gamma(a + 1), starting at Q(1/2, y) = erfc(sqrt(y)) or
// Q(1, y) = e^-y, so no general incomplete gamma code is needed. Used at construction time only.
#pragma once

namespace skel::predict::internal {

// P(X > x) for X ~ chi-square(dof). dof in 1..64; x >= 0.
double ChiSquareUpperTail(double x, int dof);

// The x with P(X <= x) = probability, for probability in (0, 1) and dof in 1..64, to a relative
// accuracy of about 1e-12 (bisection on the upper tail, which keeps its precision near 1).
double ChiSquareQuantile(double probability, int dof);

}  // namespace skel::predict::internal
