// The variable-turn process model against numerical integration and closed forms.
#include "core/predict/internal/vtm_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace skel::predict::internal {
namespace {

// p' = v, v' = w x v with w constant, by classical RK4 with `steps` equal steps.
Vector9d IntegrateRk4(const Vector9d& x0, double dt_s, int steps) {
  const Eigen::Vector3d w = x0.segment<3>(6);
  Eigen::Vector3d p = x0.segment<3>(0);
  Eigen::Vector3d v = x0.segment<3>(3);
  const double h = dt_s / steps;
  for (int i = 0; i < steps; ++i) {
    const Eigen::Vector3d k1p = v;
    const Eigen::Vector3d k1v = w.cross(v);
    const Eigen::Vector3d k2p = v + 0.5 * h * k1v;
    const Eigen::Vector3d k2v = w.cross(k2p);
    const Eigen::Vector3d k3p = v + 0.5 * h * k2v;
    const Eigen::Vector3d k3v = w.cross(k3p);
    const Eigen::Vector3d k4p = v + h * k3v;
    const Eigen::Vector3d k4v = w.cross(k4p);
    p += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
    v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
  Vector9d out;
  out << p, v, w;
  return out;
}

Eigen::Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// Random states (markers up to 12 m/s, turns of up to 4 rad per interval) over frame
// intervals from 960 Hz to 4 Hz: both the series and the sine/cosine branch, against RK4.
TEST(VtmModelTest, MatchesRk4OnRandomStates) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double dts[] = {1.0 / 960.0, 1.0 / 120.0, 1.0 / 30.0, 0.25};
  int series = 0;
  int trig = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double dt = dts[trial % 4];
    Vector9d x;
    x.segment<3>(0) = 2000.0 * RandomUnit(rng);
    x.segment<3>(3) = 12000.0 * uniform(rng) * RandomUnit(rng);
    // Half the states with theta = |w| T < 1 (series), half with theta in [1, 4).
    const double theta_target = trial % 2 == 0 ? uniform(rng) : 1.0 + 3.0 * uniform(rng);
    const double w_norm = theta_target / dt;
    x.segment<3>(6) = w_norm * RandomUnit(rng);
    const double theta = w_norm * dt;
    (theta * theta < kVtmSeriesThetaSquared ? series : trig)++;

    const int steps = std::max(200, static_cast<int>(400.0 * theta));
    const Vector9d reference = IntegrateRk4(x, dt, steps);
    const Vector9d model = PropagateVtm(x, dt);
    const double speed = x.segment<3>(3).norm();
    const double tolerance_p = 1e-9 * (speed * dt + 1.0);  // mm
    const double tolerance_v = 1e-9 * (speed + 1.0);       // mm/s
    ASSERT_LT((model.segment<3>(0) - reference.segment<3>(0)).norm(), tolerance_p)
        << "trial " << trial << " theta " << theta;
    ASSERT_LT((model.segment<3>(3) - reference.segment<3>(3)).norm(), tolerance_v)
        << "trial " << trial << " theta " << theta;
    ASSERT_EQ(model.segment<3>(6), x.segment<3>(6));
    // A rotation keeps |v| and v's component along w.
    const Eigen::Vector3d v1 = model.segment<3>(3);
    EXPECT_NEAR(v1.norm(), speed, 1e-12 * speed + 1e-12);
    EXPECT_NEAR(v1.dot(x.segment<3>(6)), x.segment<3>(3).dot(x.segment<3>(6)),
                1e-11 * speed * w_norm + 1e-12);
  }
  EXPECT_GE(series, 1000);
  EXPECT_GE(trig, 990);
}

// Tiny and zero turn rates: the series branch, checked against RK4 and, for w = 0 exactly,
// against the constant-velocity model bit for bit.
TEST(VtmModelTest, TinyAndZeroTurnRates) {
  const double dt = 1.0 / 120.0;
  Vector9d x;
  x << 100.0, -200.0, 900.0, 1500.0, -300.0, 700.0, 0.0, 0.0, 0.0;
  const Vector9d constant_velocity = PropagateVtm(x, dt);
  EXPECT_EQ(constant_velocity.segment<3>(0), x.segment<3>(0) + dt * x.segment<3>(3));
  EXPECT_EQ(constant_velocity.segment<3>(3), x.segment<3>(3));

  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  for (const double theta : {1e-300, 1e-150, 1e-12, 1e-8, 1e-6, 1e-4, 1e-2, 0.1, 0.5, 0.9999999}) {
    x.segment<3>(6) = (theta / dt) * axis;
    const Vector9d model = PropagateVtm(x, dt);
    const Vector9d reference = IntegrateRk4(x, dt, 400);
    const double speed = x.segment<3>(3).norm();
    EXPECT_LT((model.segment<3>(0) - reference.segment<3>(0)).norm(), 1e-11 * speed * dt)
        << "theta " << theta;
    EXPECT_LT((model.segment<3>(3) - reference.segment<3>(3)).norm(), 1e-11 * speed)
        << "theta " << theta;
    EXPECT_TRUE(model.allFinite());
  }
}

// The series and the closed forms (in long double) agree on the series' whole range, and the
// two branches meet at the threshold.
TEST(VtmModelTest, SeriesMatchesClosedFormAndBranchesMeet) {
  const double dt = 1.0 / 120.0;
  for (double theta = 0.01; theta < 1.0; theta += 0.001) {
    const double w = theta / dt;
    const VtmCoefficients c = ComputeVtmCoefficients(w * w, dt);
    const long double t = theta;
    const long double wl = w;
    const long double rot_sin = std::sin(t) / wl;
    const long double rot_cos = (1.0L - std::cos(t)) / (wl * wl);
    const long double int_sin = (t - std::sin(t)) / (wl * wl * wl);
    EXPECT_NEAR(c.rot_sin, static_cast<double>(rot_sin), 1e-14 * std::fabs(c.rot_sin));
    EXPECT_NEAR(c.rot_cos, static_cast<double>(rot_cos), 1e-14 * std::fabs(c.rot_cos));
    EXPECT_NEAR(c.int_sin, static_cast<double>(int_sin), 1e-13 * std::fabs(c.int_sin));
  }
  const double w_threshold = std::sqrt(kVtmSeriesThetaSquared) / dt;
  const double below = std::nextafter(w_threshold * w_threshold, 0.0);
  const double above = std::nextafter(w_threshold * w_threshold, 1e300);
  const VtmCoefficients a = ComputeVtmCoefficients(below, dt);
  const VtmCoefficients b = ComputeVtmCoefficients(above, dt);
  EXPECT_NEAR(a.rot_sin, b.rot_sin, 1e-14 * a.rot_sin);
  EXPECT_NEAR(a.rot_cos, b.rot_cos, 1e-14 * a.rot_cos);
  EXPECT_NEAR(a.int_sin, b.int_sin, 1e-13 * a.int_sin);
}

}  // namespace
}  // namespace skel::predict::internal
