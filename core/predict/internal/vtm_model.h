// The variable-turn model (VTM): the process model of the marker filter (DESIGN section 3.1).
//
// State x = (p, v, w): position p (mm), velocity v (mm/s), turn-rate vector w (rad/s), all in the
// world frame. Over an interval T the velocity turns about w at the constant rate |w| and the
// position integrates the turning velocity exactly. With theta = |w| T and [w]x the cross-product
// matrix (so [w]x^2 v = w x (w x v)):
//
//   v(T) = exp(T [w]x) v = v + (sin theta / |w|) w x v + ((1 - cos theta) / |w|^2) w x (w x v)
//   p(T) = p + integral_0^T v(s) ds
//        = p + T v + ((1 - cos theta) / |w|^2) w x v + ((theta - sin theta) / |w|^3) w x (w x v)
//   w(T) = w
//
// (the second line is the first integrated term by term). The three coefficients are written as
// T^k times an even function of theta; below kVtmSeriesThetaSquared those functions are evaluated
// from their Taylor series in theta^2, which is exact to rounding there and avoids both the
// cancellation of (theta - sin theta) for small theta and the square root and sine/cosine calls
// (at 120 Hz, |w| < 120 rad/s stays on the series; at 960 Hz, everything does). w = 0 is the
// constant-velocity model exactly.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>

namespace skel::predict::internal {

using Vector9d = Eigen::Matrix<double, 9, 1>;

// theta^2 below which the coefficients come from the series (theta < 1). The series are cut
// after the theta^16 term: the first omitted term is below 1e-17 relative at the threshold.
inline constexpr double kVtmSeriesThetaSquared = 1.0;

struct VtmCoefficients {
  double rot_sin = 0.0;  // sin(theta) / |w|, s
  double rot_cos = 0.0;  // (1 - cos(theta)) / |w|^2, s^2
  double int_sin = 0.0;  // (theta - sin(theta)) / |w|^3, s^3
};

namespace vtm_detail {

// Coefficients c_k = (-1)^k / (2k + first)!, k = 0..8, of the three series in u = theta^2.
constexpr std::array<double, 9> SeriesCoefficients(int first) {
  std::array<double, 9> c{};
  double factorial = 1.0;
  for (int n = 2; n <= first; ++n) factorial *= n;
  for (int k = 0; k < 9; ++k) {
    c[static_cast<std::size_t>(k)] = (k % 2 == 0 ? 1.0 : -1.0) / factorial;
    factorial *= (2.0 * k + first + 1) * (2.0 * k + first + 2);
  }
  return c;
}
inline constexpr std::array<double, 9> kSinc = SeriesCoefficients(1);          // sin(t)/t
inline constexpr std::array<double, 9> kCosc = SeriesCoefficients(2);          // (1-cos t)/t^2
inline constexpr std::array<double, 9> kSincIntegral = SeriesCoefficients(3);  // (t-sin t)/t^3

// sum_k c_k u^k by Estrin's scheme: the same terms as Horner's rule, but evaluated in a tree of
// depth 4 instead of a chain of 8 multiply-adds (this runs 21 times per marker per frame).
inline double Series(double u, double u2, double u4, const std::array<double, 9>& c) {
  const double p01 = c[0] + c[1] * u;
  const double p23 = c[2] + c[3] * u;
  const double p45 = c[4] + c[5] * u;
  const double p67 = c[6] + c[7] * u;
  const double q03 = p01 + p23 * u2;
  const double q47 = p45 + p67 * u2;
  return q03 + (q47 + c[8] * u4) * u4;
}

}  // namespace vtm_detail

// The coefficients for |w|^2 = w_squared (rad^2/s^2) over dt_s seconds.
inline VtmCoefficients ComputeVtmCoefficients(double w_squared, double dt_s) {
  const double u = w_squared * dt_s * dt_s;  // theta^2
  VtmCoefficients c;
  if (u < kVtmSeriesThetaSquared) {
    const double u2 = u * u;
    const double u4 = u2 * u2;
    c.rot_sin = dt_s * vtm_detail::Series(u, u2, u4, vtm_detail::kSinc);
    c.rot_cos = dt_s * dt_s * vtm_detail::Series(u, u2, u4, vtm_detail::kCosc);
    c.int_sin = dt_s * dt_s * dt_s * vtm_detail::Series(u, u2, u4, vtm_detail::kSincIntegral);
  } else {
    const double w_norm = std::sqrt(w_squared);
    const double theta = w_norm * dt_s;
    const double sin_theta = std::sin(theta);
    const double cos_theta = std::cos(theta);
    c.rot_sin = sin_theta / w_norm;
    c.rot_cos = (1.0 - cos_theta) / w_squared;
    c.int_sin = (theta - sin_theta) / (w_squared * w_norm);
  }
  return c;
}

// The position and velocity increments for velocity v and turn rate w under coefficients c.
// Linear in v. Written out in scalars: this runs ten times per marker per frame.
inline void ApplyVtm(const VtmCoefficients& c, double dt_s, const Eigen::Vector3d& v,
                     const Eigen::Vector3d& w, Eigen::Vector3d* dp, Eigen::Vector3d* v_out) {
  const double a0 = w[1] * v[2] - w[2] * v[1];  // w x v
  const double a1 = w[2] * v[0] - w[0] * v[2];
  const double a2 = w[0] * v[1] - w[1] * v[0];
  const double b0 = w[1] * a2 - w[2] * a1;  // w x (w x v)
  const double b1 = w[2] * a0 - w[0] * a2;
  const double b2 = w[0] * a1 - w[1] * a0;
  (*dp)[0] = dt_s * v[0] + c.rot_cos * a0 + c.int_sin * b0;
  (*dp)[1] = dt_s * v[1] + c.rot_cos * a1 + c.int_sin * b1;
  (*dp)[2] = dt_s * v[2] + c.rot_cos * a2 + c.int_sin * b2;
  (*v_out)[0] = v[0] + c.rot_sin * a0 + c.rot_cos * b0;
  (*v_out)[1] = v[1] + c.rot_sin * a1 + c.rot_cos * b1;
  (*v_out)[2] = v[2] + c.rot_sin * a2 + c.rot_cos * b2;
}

// x(T) from x(0) under the VTM; see the top of this file.
inline Vector9d PropagateVtm(const Vector9d& x, double dt_s) {
  const Eigen::Vector3d v = x.segment<3>(3);
  const Eigen::Vector3d w = x.segment<3>(6);
  const VtmCoefficients c = ComputeVtmCoefficients(w.squaredNorm(), dt_s);
  Eigen::Vector3d dp;
  Eigen::Vector3d v_out;
  ApplyVtm(c, dt_s, v, w, &dp, &v_out);
  Vector9d out;
  out << x.segment<3>(0) + dp, v_out, w;
  return out;
}

}  // namespace skel::predict::internal
