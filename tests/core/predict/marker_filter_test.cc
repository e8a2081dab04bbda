// The per-marker VTM unscented Kalman filter: tracking, constraints, gating, recovery and the
// real-time promise. Every test has a known answer; the tolerances are stated where they are
// used, and each comparison test also shows that the alternative fails the same bound.
#include "core/predict/marker_filter.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <string>

#include "core/predict/internal/unscented.h"
#include "core/predict/internal/vtm_model.h"
#include "tests/support/alloc_counter.h"

namespace skel::predict {
namespace {

constexpr double kRateHz = 120.0;
constexpr double kDt = 1.0 / kRateHz;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// A circle (climb = 0) or helix (climb != 0) about `axis`, at `turns_per_s`.
struct Helix {
  Eigen::Vector3d center = Eigen::Vector3d(100.0, -400.0, 1000.0);
  double radius_mm = 300.0;
  double turns_per_s = 1.0;
  double climb_mm_per_s = 0.0;
  Eigen::Matrix3d R_WH = Eigen::Matrix3d::Identity();  // the helix frame's orientation

  [[nodiscard]] Eigen::Vector3d Position(double t) const {
    const double a = kTwoPi * turns_per_s * t;
    const Eigen::Vector3d p_H(radius_mm * std::cos(a), radius_mm * std::sin(a), climb_mm_per_s * t);
    return center + R_WH * p_H;
  }
};

Helix TiltedHelix() {
  Helix h;
  h.radius_mm = 250.0;
  h.turns_per_s = 0.8;
  h.climb_mm_per_s = 400.0;
  h.R_WH = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()).toRotationMatrix();
  return h;
}

// A constant-velocity Kalman filter (the DESIGN 3.1 baseline), linear and per axis, with the
// same white-noise-acceleration density and initial velocity sigma as the marker filter.
class ConstantVelocityFilter {
 public:
  ConstantVelocityFilter(double acceleration_psd, double velocity_sigma)
      : q_(acceleration_psd), velocity_sigma_(velocity_sigma) {}

  void Initialize(const Eigen::Vector3d& p, double sigma) {
    p_ = p;
    v_.setZero();
    P_ << sigma * sigma, 0.0, 0.0, velocity_sigma_ * velocity_sigma_;
  }
  void Predict(double dt) {
    p_ += dt * v_;
    Eigen::Matrix2d F;
    F << 1.0, dt, 0.0, 1.0;
    Eigen::Matrix2d Q;
    Q << q_ * dt * dt * dt / 3.0, q_ * dt * dt / 2.0, q_ * dt * dt / 2.0, q_ * dt;
    P_ = F * P_ * F.transpose() + Q;
  }
  void Update(const Eigen::Vector3d& z, double sigma) {
    const double s = P_(0, 0) + sigma * sigma;
    const Eigen::Vector2d k = P_.col(0) / s;
    const Eigen::Vector3d nu = z - p_;
    p_ += k(0) * nu;
    v_ += k(1) * nu;
    P_ -= k * P_.row(0);
  }
  [[nodiscard]] const Eigen::Vector3d& position() const { return p_; }

 private:
  double q_;
  double velocity_sigma_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  Eigen::Matrix2d P_ = Eigen::Matrix2d::Identity();
};

struct TrackingErrors {
  double filter_rmse = 0.0;       // posterior position vs truth over the converged frames, mm
  double measurement_rmse = 0.0;  // raw measurements vs truth over the same frames, mm
  double gap_max = 0.0;           // largest prediction error during the gap, mm
  double gap_max_cv = 0.0;        // the same for the constant-velocity baseline, mm
};

// Tracks `path` at 120 Hz with 1 mm Gaussian noise per axis: converge for 1 s, score 2 s of
// filtering, then 0.25 s of pure prediction. The constant-velocity baseline gets the same
// acceleration density and initial velocity sigma.
TrackingErrors Track(const Helix& path, const MarkerFilter::Options& options, std::uint64_t seed) {
  constexpr int kConverged = 120;
  constexpr int kGapStart = 360;
  constexpr int kGapFrames = 30;  // 0.25 s
  constexpr double kNoise = 1.0;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, kNoise);
  auto measure = [&](double t) {
    return Eigen::Vector3d(path.Position(t) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  };

  MarkerFilter filter(options);
  ConstantVelocityFilter cv(options.acceleration_psd, options.initial_velocity_sigma);
  const Eigen::Vector3d z0 = measure(0.0);
  filter.Initialize(z0, kNoise);
  cv.Initialize(z0, kNoise);

  TrackingErrors errors;
  double sum_filter = 0.0;
  double sum_measurement = 0.0;
  int scored = 0;
  for (int k = 1; k < kGapStart + kGapFrames; ++k) {
    const double t = k * kDt;
    const Eigen::Vector3d truth = path.Position(t);
    filter.Predict(kDt);
    cv.Predict(kDt);
    if (k < kGapStart) {
      const Eigen::Vector3d z = measure(t);
      Measurement m;
      m.SetPosition(z, kNoise);
      const UpdateSummary summary = filter.Update(m);
      // (During convergence, with the small process noise of SmoothPathOptions, an early
      // measurement can fail the gate before w is learned; once converged none may.)
      if (k >= kConverged) {
        EXPECT_EQ(summary.position, Fusion::kFused) << "frame " << k;
      }
      cv.Update(z, kNoise);
      if (k >= kConverged) {
        sum_filter += (filter.position() - truth).squaredNorm();
        sum_measurement += (z - truth).squaredNorm();
        ++scored;
      }
    } else {
      errors.gap_max = std::max(errors.gap_max, (filter.position() - truth).norm());
      errors.gap_max_cv = std::max(errors.gap_max_cv, (cv.position() - truth).norm());
    }
  }
  errors.filter_rmse = std::sqrt(sum_filter / scored);
  errors.measurement_rmse = std::sqrt(sum_measurement / scored);
  return errors;
}

// Noise matched to these synthetic paths, whose only acceleration is the turn and whose turn
// rate is constant (the defaults are tuned for human motion, which is far less regular; see
// DefaultOptionsStillBeatConstantVelocityInGaps).
MarkerFilter::Options SmoothPathOptions() {
  MarkerFilter::Options options;
  options.acceleration_psd = 1e4;
  options.turn_rate_psd = 0.1;
  return options;
}

// Test 2: a circle of radius 300 mm at 1 rev/s (1.9 m/s, 11.8 m/s^2 centripetal).
TEST(MarkerFilterTest, TracksCircleAndPredictsThroughGap) {
  const TrackingErrors e = Track(Helix(), SmoothPathOptions(), 7);
  // The 3D noise RMS is sqrt(3) mm; the filter must be clearly below it (about 0.5 of it over
  // 20 seeds, at most 0.54).
  EXPECT_NEAR(e.measurement_rmse, std::sqrt(3.0), 0.15);
  EXPECT_LT(e.filter_rmse, 0.65 * e.measurement_rmse);
  // 0.25 s without data is a quarter turn: the VTM follows it (largest error 2 to 14 mm over 20
  // seeds), straight-line prediction cannot (about 400 mm).
  EXPECT_LT(e.gap_max, 20.0);
  EXPECT_GT(e.gap_max_cv, 200.0);
  EXPECT_GT(e.gap_max_cv, 10.0 * e.gap_max);
}

// Test 2, helix: radius 250 mm, 0.8 rev/s, climbing 400 mm/s about a tilted axis. Its turn
// rate (5 rad/s about the axis) has a component of 1.2 rad/s along v. That component does not
// show in one frame's acceleration but does in how the acceleration turns, so it is observable
// over several frames; removing it after each update (DESIGN 3.1, Options::project_turn_rate)
// makes the model follow the osculating circle instead of the helix, which costs accuracy in
// long gaps (on real recordings it still helps slightly; see marker_filter.cc).
TEST(MarkerFilterTest, TracksHelixAndPredictsThroughGap) {
  MarkerFilter::Options options = SmoothPathOptions();
  options.project_turn_rate = false;
  const TrackingErrors e = Track(TiltedHelix(), options, 11);
  EXPECT_NEAR(e.measurement_rmse, std::sqrt(3.0), 0.15);
  EXPECT_LT(e.filter_rmse, 0.65 * e.measurement_rmse);  // 20 seeds: 0.47 to 0.54
  EXPECT_LT(e.gap_max, 20.0);                           // 20 seeds: 2 to 14 mm; CV 210 mm
  EXPECT_GT(e.gap_max_cv, 10.0 * e.gap_max);

  // With the projection the model cannot represent the helix: with process noise this small
  // it barely filters (ratio 0.9 to 1.0). With ten times the noise (1e5, 1) it filters and
  // predicts the gap with a larger but bounded error (20 seeds: ratio 0.65 to 0.71, gap 76 to
  // 100 mm), still well ahead of constant velocity.
  MarkerFilter::Options projected_options;
  projected_options.acceleration_psd = 1e5;
  projected_options.turn_rate_psd = 1.0;
  const TrackingErrors projected = Track(TiltedHelix(), projected_options, 11);
  EXPECT_LT(projected.filter_rmse, 0.8 * projected.measurement_rmse);
  EXPECT_LT(projected.gap_max, 130.0);
  EXPECT_LT(projected.gap_max, 0.6 * projected.gap_max_cv);
}

// With the default (human-motion) noise the turn is mostly absorbed as random acceleration, so
// the gap error is larger (about 110 mm on the circle, 130 mm on the helix), but the VTM still
// beats constant velocity (about 375 and 210 mm).
// Single runs vary a lot (the gap starts from one noisy velocity), so this compares means over
// 16 seeds: VTM / CV is about 0.38 on the circle and 0.65 on the helix.
TEST(MarkerFilterTest, DefaultOptionsStillBeatConstantVelocityInGaps) {
  const Helix paths[] = {Helix(), TiltedHelix()};
  const double bounds[] = {0.5, 0.85};
  for (int i = 0; i < 2; ++i) {
    double vtm = 0.0;
    double cv = 0.0;
    for (std::uint64_t seed = 100; seed < 116; ++seed) {
      const TrackingErrors e = Track(paths[i], MarkerFilter::Options(), seed);
      EXPECT_LT(e.filter_rmse, e.measurement_rmse);
      vtm += e.gap_max;
      cv += e.gap_max_cv;
    }
    EXPECT_LT(vtm, bounds[i] * cv) << (i == 0 ? "circle" : "helix");
  }
}

// A converged filter on the circle, at time t (for tests that need a realistic prediction).
MarkerFilter ConvergedOnCircle(const Helix& path, int frames, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  MarkerFilter filter;
  filter.Initialize(path.Position(0.0), 1.0);
  for (int k = 1; k <= frames; ++k) {
    filter.Predict(kDt);
    Measurement m;
    m.SetPosition(path.Position(k * kDt) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)),
                  1.0);
    filter.Update(m);
  }
  return filter;
}

// A filter whose prediction is at p with an isotropic 20 mm position uncertainty.
MarkerFilter WithPrediction(const Eigen::Vector3d& p) {
  MarkerFilter filter;
  StateVector x;
  x << p, 500.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  StateVector variances;
  variances << 400.0, 400.0, 400.0, 200.0 * 200.0, 200.0 * 200.0, 200.0 * 200.0, 1.0, 1.0, 1.0;
  filter.SetState(x, variances.asDiagonal());
  return filter;
}

// Test 3: one neighbour at the right distance pulls a prediction 30 mm off onto its sphere,
// along the sphere's normal.
TEST(MarkerFilterTest, DistanceConstraintPullsOntoSphere) {
  const Eigen::Vector3d p_WN(0.0, 0.0, 0.0);
  const double d = 250.0;
  const Eigen::Vector3d predicted(280.0, 12.0, -8.0);
  MarkerFilter filter = WithPrediction(predicted);
  const double error_before = (predicted - p_WN).norm() - d;
  ASSERT_GT(error_before, 29.0);

  Measurement m;
  m.AddDistance(p_WN, d, 1.0);
  const UpdateSummary summary = filter.Update(m);
  ASSERT_EQ(summary.distances[0], Fusion::kFused);
  EXPECT_EQ(summary.rows_fused, 1);
  const double error_after = (filter.position() - p_WN).norm() - d;
  EXPECT_LT(std::fabs(error_after), 0.1 * error_before);
  EXPECT_LT(std::fabs(error_after), 3.0);
  // The move is along the normal (radial); its tangential part is small.
  const Eigen::Vector3d move = filter.position() - predicted;
  const Eigen::Vector3d normal = (predicted - p_WN).normalized();
  const double radial = std::fabs(move.dot(normal));
  EXPECT_LT((move - move.dot(normal) * normal).norm(), 0.1 * radial);
}

// Test 3: two neighbours pull a prediction onto the circle where their spheres meet.
TEST(MarkerFilterTest, TwoDistanceConstraintsPullOntoCircle) {
  const Eigen::Vector3d truth(250.0, 100.0, 50.0);
  const Eigen::Vector3d p_WN1(0.0, 0.0, 0.0);
  const Eigen::Vector3d p_WN2(0.0, 300.0, 0.0);
  const double d1 = (truth - p_WN1).norm();
  const double d2 = (truth - p_WN2).norm();
  const Eigen::Vector3d predicted = truth + Eigen::Vector3d(25.0, -15.0, 10.0);
  const double before1 = std::fabs((predicted - p_WN1).norm() - d1);
  const double before2 = std::fabs((predicted - p_WN2).norm() - d2);
  ASSERT_GT(before1, 10.0);
  ASSERT_GT(before2, 10.0);

  MarkerFilter filter = WithPrediction(predicted);
  Measurement m;
  m.AddDistance(p_WN1, d1, 1.0);
  m.AddDistance(p_WN2, d2, 1.0);
  const UpdateSummary summary = filter.Update(m);
  ASSERT_EQ(summary.distances[0], Fusion::kFused);
  ASSERT_EQ(summary.distances[1], Fusion::kFused);
  EXPECT_EQ(summary.rows_fused, 2);
  const double after1 = std::fabs((filter.position() - p_WN1).norm() - d1);
  const double after2 = std::fabs((filter.position() - p_WN2).norm() - d2);
  EXPECT_LT(after1, 0.1 * before1);
  EXPECT_LT(after2, 0.1 * before2);
  EXPECT_LT(after1, 3.0);
  EXPECT_LT(after2, 3.0);
}

// Test 4: a single-camera ray moves the estimate onto the ray, not along it. With an isotropic
// prior the Bayesian update is the perpendicular projection, so the part along the ray must not
// change.
TEST(MarkerFilterTest, RayConstraintMovesOntoRayNotAlongIt) {
  const Eigen::Vector3d p_WO(-2000.0, 500.0, 2500.0);  // the camera
  const Eigen::Vector3d truth(100.0, 200.0, 900.0);
  const Eigen::Vector3d u = (truth - p_WO).normalized();
  Eigen::Vector3d perpendicular = u.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d predicted = truth + 15.0 * perpendicular + 10.0 * u;

  MarkerFilter filter = WithPrediction(predicted);
  Measurement m;
  m.SetRay(p_WO, 3.0 * u, 1.0);  // the direction need not be unit
  const UpdateSummary summary = filter.Update(m);
  ASSERT_EQ(summary.ray, Fusion::kFused);
  EXPECT_EQ(summary.rows_fused, 2);

  auto distance_to_ray = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - p_WO;
    return (d - d.dot(u) * u).norm();
  };
  EXPECT_NEAR(distance_to_ray(predicted), 15.0, 1e-9);
  EXPECT_LT(distance_to_ray(filter.position()), 1.0);
  const Eigen::Vector3d move = filter.position() - predicted;
  const double along = std::fabs(move.dot(u));
  const double across = (move - move.dot(u) * u).norm();
  EXPECT_GT(across, 14.0);
  EXPECT_LT(along, 0.01 * across);
}

// Test 5: a 100 mm spike in one measured position is gated, the estimate keeps the prediction,
// and tracking goes on. Without the gate the same spike moves the estimate far off.
TEST(MarkerFilterTest, GatingRejectsSpike) {
  const Helix path;
  constexpr int kSpikeFrame = 240;
  const Eigen::Vector3d spike = 100.0 * Eigen::Vector3d(0.6, 0.0, 0.8);
  for (const bool gate : {true, false}) {
    MarkerFilter::Options options;
    options.gate = gate;
    MarkerFilter filter(options);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 1.0);
    filter.Initialize(path.Position(0.0), 1.0);
    double error_at_spike = 0.0;
    double max_error_before = 0.0;             // over the converged frames before the spike
    double max_prediction_error_before = 0.0;  // the same, before each update
    double max_error_after = 0.0;
    int gated = 0;
    for (int k = 1; k < 300; ++k) {
      const Eigen::Vector3d truth = path.Position(k * kDt);
      Eigen::Vector3d z = truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      if (k == kSpikeFrame) z += spike;
      filter.Predict(kDt);
      if (k >= 120 && k < kSpikeFrame) {
        max_prediction_error_before =
            std::max(max_prediction_error_before, (filter.position() - truth).norm());
      }
      Measurement m;
      m.SetPosition(z, 1.0);
      const UpdateSummary summary = filter.Update(m);
      if (summary.position == Fusion::kGated) ++gated;
      const double error = (filter.position() - truth).norm();
      if (k == kSpikeFrame) {
        error_at_spike = error;
        if (gate) {
          EXPECT_EQ(summary.position, Fusion::kGated);
          EXPECT_GT(summary.position_nis, filter.gate_threshold(3));
          EXPECT_EQ(summary.rows_fused, 0);
        }
      }
      if (k >= 120 && k < kSpikeFrame) max_error_before = std::max(max_error_before, error);
      if (k > kSpikeFrame) max_error_after = std::max(max_error_after, error);
    }
    if (gate) {
      EXPECT_EQ(gated, 1);  // only the spike
      // Undisturbed: at the spike the estimate is the one-frame prediction, no worse than the
      // predictions of ordinary frames (a few mm with the default noise), and after the spike
      // the estimates are as good as before it.
      EXPECT_LT(error_at_spike, 10.0);  // a tenth of the spike; 1 to 7 mm over 40 seeds
      EXPECT_LE(error_at_spike, max_prediction_error_before);
      EXPECT_LT(max_error_after, max_error_before + 1.0);
    } else {
      EXPECT_EQ(gated, 0);
      EXPECT_GT(error_at_spike, 30.0);
    }
  }
}

// Each part is gated on its own: a spiked position does not take good distances with it.
TEST(MarkerFilterTest, GatedPositionKeepsGoodConstraints) {
  const Eigen::Vector3d truth(250.0, 100.0, 50.0);
  const Eigen::Vector3d p_WN(0.0, 0.0, 0.0);
  MarkerFilter filter = WithPrediction(truth + Eigen::Vector3d(5.0, -3.0, 2.0));
  Measurement m;
  m.SetPosition(truth + Eigen::Vector3d(0.0, 0.0, 150.0), 1.0);  // 7.5 sigma of the prior
  m.AddDistance(p_WN, (truth - p_WN).norm(), 1.0);
  const UpdateSummary summary = filter.Update(m);
  EXPECT_EQ(summary.position, Fusion::kGated);
  EXPECT_EQ(summary.distances[0], Fusion::kFused);
  EXPECT_EQ(summary.rows_fused, 1);
  EXPECT_TRUE(summary.any_gated());
  // Within the prior's curvature offset: the posterior mean of a 20 mm cloud cut by a sphere of
  // radius 272 mm lies inside the sphere by about 20^2 / 272 = 1.5 mm.
  EXPECT_NEAR((filter.position() - p_WN).norm(), (truth - p_WN).norm(), 3.0);
}

// A marker that really jumps (or a filter that went wrong in a gap) fails the gate frame after
// frame; after reinitialize_after_gated_s the filter re-acquires it from two gated positions.
TEST(MarkerFilterTest, PersistentJumpIsReacquired) {
  MarkerFilter filter;
  const Eigen::Vector3d v(800.0, -300.0, 100.0);  // mm/s
  filter.Initialize(Eigen::Vector3d::Zero(), 1.0);
  const Eigen::Vector3d jump(0.0, 120.0, 0.0);
  int reinitialized_at = -1;
  for (int k = 1; k < 200; ++k) {
    const Eigen::Vector3d truth = k * kDt * v + (k >= 100 ? jump : Eigen::Vector3d::Zero());
    filter.Predict(kDt);
    Measurement m;
    m.SetPosition(truth, 1.0);
    const UpdateSummary summary = filter.Update(m);
    if (k == 100 || k == 101) {
      EXPECT_EQ(summary.position, Fusion::kGated) << k;
    }
    if (summary.reinitialized) reinitialized_at = k;
    if (k == 199) {
      EXPECT_LT((filter.position() - truth).norm(), 1.0);
      EXPECT_LT((filter.velocity() - v).norm(), 20.0);
    }
  }
  // Gated at 100 (t0), 101 (t0 + 8.3 ms), 102 (t0 + 16.7 ms >= 15 ms): re-initialised there.
  EXPECT_EQ(reinitialized_at, 102);
  EXPECT_EQ(filter.reinitialize_count(), 1);
  EXPECT_EQ(filter.reset_count(), 0);
}

// Test 6: a NaN in the covariance makes the next Predict reset around the last good position;
// the filter then converges again.
TEST(MarkerFilterTest, NanCovarianceResetsAndRecovers) {
  const Helix path;
  MarkerFilter filter = ConvergedOnCircle(path, 120, 5);
  const Eigen::Vector3d last_good = filter.position();
  StateCovariance broken = filter.covariance();
  broken(4, 4) = std::numeric_limits<double>::quiet_NaN();
  filter.SetState(filter.state(), broken);

  const PredictSummary predicted = filter.Predict(kDt);
  EXPECT_TRUE(predicted.reset);
  EXPECT_EQ(filter.reset_count(), 1);
  EXPECT_TRUE(filter.state().allFinite());
  EXPECT_TRUE(filter.covariance().allFinite());
  EXPECT_LT((filter.position() - last_good).norm(), 1e-9);
  // The reset covariance (100 mm) plus one frame of process noise.
  EXPECT_NEAR(std::sqrt(filter.covariance()(0, 0)), filter.options().reset_position_sigma, 3.0);

  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 1.0);
  double final_error = 0.0;
  for (int k = 122; k < 242; ++k) {
    const Eigen::Vector3d truth = path.Position(k * kDt);
    Measurement m;
    m.SetPosition(truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), 1.0);
    const UpdateSummary summary = filter.Update(m);
    EXPECT_FALSE(summary.reset);
    filter.Predict(kDt);
    final_error = (filter.position() - path.Position((k + 1) * kDt)).norm();
  }
  EXPECT_EQ(filter.reset_count(), 1);
  EXPECT_LT(final_error, 5.0);  // a one-frame prediction, converged again
}

// A finite covariance that is not positive definite at all also resets; one that is only
// semidefinite by rounding is rescued by jitter without a reset.
TEST(MarkerFilterTest, IndefiniteCovarianceResetsSemidefiniteIsJittered) {
  MarkerFilter filter = WithPrediction(Eigen::Vector3d(1.0, 2.0, 3.0));
  filter.SetState(filter.state(), -StateCovariance::Identity());
  EXPECT_TRUE(filter.Predict(kDt).reset);
  EXPECT_EQ(filter.reset_count(), 1);

  // Rank 8: position x and y perfectly correlated.
  StateCovariance P = StateCovariance::Identity();
  P(0, 1) = P(1, 0) = 1.0;
  filter.SetState(filter.state(), P);
  const PredictSummary summary = filter.Predict(kDt);
  EXPECT_TRUE(summary.jittered);
  EXPECT_FALSE(summary.reset);
  EXPECT_EQ(filter.reset_count(), 1);
  EXPECT_EQ(Eigen::LLT<StateCovariance>(filter.covariance()).info(), Eigen::Success);
}

// Test 7: thousands of Predict + Update steps of every kind allocate nothing.
TEST(MarkerFilterTest, PredictAndUpdateDoNotAllocate) {
  const Helix path = TiltedHelix();
  std::array<MarkerFilter, 4> filters;
  for (std::size_t i = 0; i < filters.size(); ++i) filters[i].Initialize(path.Position(0.0), 1.0);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> noise(0.0, 1.0);
  int fused_rows = 0;
  int gated = 0;

  skel::testing::AllocationCounter counter;
  for (int k = 1; k <= 5000; ++k) {
    const double t = k * kDt;
    const Eigen::Vector3d truth = path.Position(t);
    for (std::size_t i = 0; i < filters.size(); ++i) {
      MarkerFilter& filter = filters[i];
      filter.Predict(kDt);
      Measurement m;
      const int kind = (k + static_cast<int>(i)) % 10;
      if (kind < 5) {
        m.SetPosition(truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), 1.0);
      } else if (kind == 5) {
        m.SetPosition(truth + Eigen::Vector3d(200.0, 0.0, 0.0), 1.0);  // a spike: gated
      } else if (kind == 6) {
        m.AddDistance(truth + Eigen::Vector3d(200.0, 0.0, 0.0), 200.0, 2.0);
        m.AddDistance(truth + Eigen::Vector3d(0.0, 150.0, 0.0), 150.0, 2.0);
        m.SetPosition(truth, 5.0);  // a rigid-transfer prediction
      } else if (kind == 7) {
        m.SetRay(truth + Eigen::Vector3d(-3000.0, 0.0, 500.0), Eigen::Vector3d(3000.0, 0.0, -500.0),
                 2.0);
        m.AddDistance(truth + Eigen::Vector3d(0.0, 0.0, 180.0), 180.0, 2.0);
      } else if (kind == 8) {
        m.SetPosition(Eigen::Vector3d::Constant(std::nan("")), 1.0);  // invalid data
      }  // kind 9: nothing, pure prediction
      const UpdateSummary summary = filter.Update(m);
      fused_rows += summary.rows_fused;
      gated += summary.any_gated() ? 1 : 0;
    }
    if (k == 2500) {  // the reset path too
      StateCovariance broken = filters[0].covariance();
      broken(0, 0) = std::nan("");
      filters[0].SetState(filters[0].state(), broken);
    }
  }
  const std::uint64_t allocations = counter.count();
  EXPECT_EQ(allocations, 0U);
  if (!skel::testing::CountsMalloc()) {
    std::cout << "note: sanitizer build, only operator new was counted (not Eigen's malloc)\n";
  }
  EXPECT_GT(fused_rows, 20000);
  EXPECT_GT(gated, 1000);
  EXPECT_EQ(filters[0].reset_count(), 1);
  for (const MarkerFilter& filter : filters) {
    EXPECT_LT((filter.position() - path.Position(5000 * kDt)).norm(), 10.0);
  }
}

// After every update the turn rate has no component along the velocity.
TEST(MarkerFilterTest, TurnRateIsPerpendicularToVelocityAfterUpdate) {
  const Helix path = TiltedHelix();
  MarkerFilter filter;
  filter.Initialize(path.Position(0.0), 1.0);
  for (int k = 1; k < 240; ++k) {
    filter.Predict(kDt);
    Measurement m;
    m.SetPosition(path.Position(k * kDt), 1.0);
    filter.Update(m);
    const Eigen::Vector3d v = filter.velocity();
    if (v.norm() > filter.options().min_projection_speed) {
      ASSERT_LT(std::fabs(filter.turn_rate().dot(v.normalized())), 1e-9) << "frame " << k;
      // And the covariance knows: w's variance along v is the small floor.
      const Eigen::Vector3d u = v.normalized();
      const double variance = u.dot(filter.covariance().block<3, 3>(6, 6) * u);
      ASSERT_NEAR(std::sqrt(variance), filter.options().projected_turn_rate_sigma, 1e-6);
    }
  }
  // The helix's true turn rate, perpendicular part: |v x a| / |v|^2.
  const double omega = kTwoPi * path.turns_per_s;
  const double speed_xy = omega * path.radius_mm;
  const double speed = std::hypot(speed_xy, path.climb_mm_per_s);
  const double expected = speed_xy * omega * path.radius_mm * omega / (speed * speed);
  EXPECT_NEAR(filter.turn_rate().norm(), expected, 0.05 * expected);
  // ... and the covariance stays symmetric positive definite.
  EXPECT_EQ(filter.covariance(), filter.covariance().transpose());
  EXPECT_EQ(Eigen::LLT<StateCovariance>(filter.covariance()).info(), Eigen::Success);
}

// A random state and a random covariance with realistic scales (mm, mm/s, rad/s).
void RandomStateAndCovariance(std::mt19937_64& rng, StateVector* x, StateCovariance* P) {
  std::normal_distribution<double> normal(0.0, 1.0);
  StateVector scale;
  scale << 10.0, 10.0, 10.0, 300.0, 300.0, 300.0, 3.0, 3.0, 3.0;
  for (int i = 0; i < kStateSize; ++i) (*x)(i) = normal(rng);
  x->segment<3>(0) *= 1000.0;
  x->segment<3>(3) *= 2000.0;
  x->segment<3>(6) *= 8.0;
  StateCovariance A;
  for (int i = 0; i < kStateSize; ++i) {
    for (int j = 0; j < kStateSize; ++j) A(i, j) = normal(rng);
  }
  const StateCovariance C = A * A.transpose() / kStateSize + 0.1 * StateCovariance::Identity();
  *P = scale.asDiagonal() * C * scale.asDiagonal();
}

// Predict exploits the model's structure (linear in p and v for fixed w, w unchanged) to
// evaluate only 7 of the 19 sigma points through the full model. It must equal the textbook
// scaled unscented transform over all 19 points from the same square root of P (the Cholesky
// factor in (w, v, p) order), plus the discretised process noise.
TEST(MarkerFilterTest, PredictEqualsFullUnscentedTransform) {
  std::mt19937_64 rng(31);
  const MarkerFilter::Options options;
  const internal::UnscentedWeights weights =
      internal::ComputeUnscentedWeights(kStateSize, options.alpha, options.beta, options.kappa);
  for (int trial = 0; trial < 200; ++trial) {
    StateVector x;
    StateCovariance P;
    RandomStateAndCovariance(rng, &x, &P);
    const double dt = trial % 2 == 0 ? kDt : 0.05;

    // Reference: permute to (w, v, p), factor, offsets back in (p, v, w), 19 points.
    Eigen::Matrix<double, kStateSize, kStateSize> permutation = Eigen::MatrixXd::Zero(9, 9);
    for (int i = 0; i < 3; ++i) {
      permutation(i, 6 + i) = 1.0;  // w first
      permutation(3 + i, 3 + i) = 1.0;
      permutation(6 + i, i) = 1.0;  // p last
    }
    const StateCovariance L_wvp =
        Eigen::LLT<StateCovariance>(permutation * P * permutation.transpose()).matrixL();
    const StateCovariance offsets = weights.gamma * permutation.transpose() * L_wvp;
    Eigen::Matrix<double, kStateSize, 19> Y;
    Y.col(0) = internal::PropagateVtm(x, dt);
    for (int j = 0; j < kStateSize; ++j) {
      Y.col(1 + j) = internal::PropagateVtm(x + offsets.col(j), dt);
      Y.col(10 + j) = internal::PropagateVtm(x - offsets.col(j), dt);
    }
    StateVector mean = weights.mean0 * Y.col(0);
    for (int i = 1; i < 19; ++i) mean += weights.other * Y.col(i);
    StateCovariance P_ref = weights.cov0 * (Y.col(0) - mean) * (Y.col(0) - mean).transpose();
    for (int i = 1; i < 19; ++i) {
      P_ref += weights.other * (Y.col(i) - mean) * (Y.col(i) - mean).transpose();
    }
    const double q = options.acceleration_psd;
    for (int a = 0; a < 3; ++a) {
      P_ref(a, a) += q * dt * dt * dt / 3.0;
      P_ref(a, 3 + a) += q * dt * dt / 2.0;
      P_ref(3 + a, a) += q * dt * dt / 2.0;
      P_ref(3 + a, 3 + a) += q * dt;
      P_ref(6 + a, 6 + a) += options.turn_rate_psd * dt;
    }

    MarkerFilter filter(options);
    filter.SetState(x, P);
    const PredictSummary summary = filter.Predict(dt);
    ASSERT_TRUE(summary.predicted);
    ASSERT_FALSE(summary.jittered);
    for (int i = 0; i < kStateSize; ++i) {
      const double tolerance = 1e-9 * (std::fabs(mean(i)) + std::sqrt(P(i, i)));
      ASSERT_NEAR(filter.state()(i), mean(i), tolerance) << "trial " << trial << " i " << i;
      for (int j = 0; j < kStateSize; ++j) {
        ASSERT_NEAR(filter.covariance()(i, j), P_ref(i, j),
                    1e-9 * std::sqrt(P_ref(i, i) * P_ref(j, j)))
            << "trial " << trial << " (" << i << ", " << j << ")";
      }
    }
  }
}

// Update computes the linear rows in closed form and the distance rows from the 7 sigma points
// that move p. It must equal the textbook unscented update over all 19 points from the Cholesky
// factor of P in (p, v, w) order.
TEST(MarkerFilterTest, UpdateEqualsFullUnscentedUpdate) {
  std::mt19937_64 rng(37);
  MarkerFilter::Options options;
  options.project_turn_rate = false;  // compare the update alone
  options.gate = false;
  const internal::UnscentedWeights weights =
      internal::ComputeUnscentedWeights(kStateSize, options.alpha, options.beta, options.kappa);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    StateVector x;
    StateCovariance P;
    RandomStateAndCovariance(rng, &x, &P);
    const Eigen::Vector3d p = x.segment<3>(0);
    const Eigen::Vector3d noise(normal(rng), normal(rng), normal(rng));
    Measurement m;
    if (trial % 4 != 3) m.SetPosition(p + 10.0 * noise, 3.0);
    const Eigen::Vector3d n1 = p + Eigen::Vector3d(200.0, 50.0 * normal(rng), -30.0);
    const Eigen::Vector3d n2 = p + Eigen::Vector3d(-40.0, 180.0, 60.0 * normal(rng));
    if (trial % 4 != 0) m.AddDistance(n1, (p - n1).norm() + 10.0 * normal(rng), 2.0);
    if (trial % 2 == 0) m.AddDistance(n2, (p - n2).norm() + 10.0 * normal(rng), 1.5);
    const Eigen::Vector3d origin(-3000.0, 1000.0, 2500.0);
    const Eigen::Vector3d u = (p + 15.0 * noise - origin).normalized();
    if (trial % 3 != 0) m.SetRay(origin, u, 2.5);

    // Reference: every row through all 19 sigma points.
    const StateCovariance L = Eigen::LLT<StateCovariance>(P).matrixL();
    const Eigen::Vector3d e1 = u.unitOrthogonal();
    const Eigen::Vector3d e2 = u.cross(e1);
    auto h = [&](const StateVector& s) {
      Eigen::VectorXd z(7);
      int r = 0;
      const Eigen::Vector3d q = s.segment<3>(0);
      if (m.has_position) {
        z.segment<3>(r) = q;
        r += 3;
      }
      if (m.has_ray) {
        z(r++) = e1.dot(q - origin);
        z(r++) = e2.dot(q - origin);
      }
      for (int k = 0; k < m.distance_count; ++k) {
        z(r++) = (q - m.distances[static_cast<std::size_t>(k)].p_WN).norm();
      }
      z.conservativeResize(r);
      return z;
    };
    Eigen::VectorXd target = h(x);
    Eigen::VectorXd variance(target.size());
    {
      int r = 0;
      if (m.has_position) {
        target.segment<3>(r) = m.p_WM;
        variance.segment<3>(r).setConstant(9.0);
        r += 3;
      }
      if (m.has_ray) {
        target.segment<2>(r).setZero();
        variance.segment<2>(r).setConstant(2.5 * 2.5);
        r += 2;
      }
      for (int k = 0; k < m.distance_count; ++k) {
        target(r) = m.distances[static_cast<std::size_t>(k)].distance_mm;
        variance(r++) = std::pow(m.distances[static_cast<std::size_t>(k)].sigma_mm, 2);
      }
    }
    const int rows = static_cast<int>(target.size());
    Eigen::MatrixXd Z(rows, 19);
    Eigen::MatrixXd X(kStateSize, 19);
    X.col(0) = x;
    for (int j = 0; j < kStateSize; ++j) {
      X.col(1 + j) = x + weights.gamma * L.col(j);
      X.col(10 + j) = x - weights.gamma * L.col(j);
    }
    for (int i = 0; i < 19; ++i) Z.col(i) = h(X.col(i));
    Eigen::VectorXd z_mean = weights.mean0 * Z.col(0);
    for (int i = 1; i < 19; ++i) z_mean += weights.other * Z.col(i);
    Eigen::MatrixXd S = weights.cov0 * (Z.col(0) - z_mean) * (Z.col(0) - z_mean).transpose();
    Eigen::MatrixXd Pxz = Eigen::MatrixXd::Zero(kStateSize, rows);
    for (int i = 1; i < 19; ++i) {
      S += weights.other * (Z.col(i) - z_mean) * (Z.col(i) - z_mean).transpose();
      Pxz += weights.other * (X.col(i) - x) * (Z.col(i) - z_mean).transpose();
    }
    S += variance.asDiagonal();
    const Eigen::MatrixXd K = Pxz * S.inverse();
    const StateVector x_ref = x + K * (target - z_mean);
    const StateCovariance P_ref = P - K * S * K.transpose();

    MarkerFilter filter(options);
    filter.SetState(x, P);
    const UpdateSummary summary = filter.Update(m);
    ASSERT_EQ(summary.rows_fused, rows) << "trial " << trial;
    for (int i = 0; i < kStateSize; ++i) {
      ASSERT_NEAR(filter.state()(i), x_ref(i), 1e-8 * (std::fabs(x_ref(i)) + std::sqrt(P(i, i))))
          << "trial " << trial << " i " << i;
      for (int j = 0; j < kStateSize; ++j) {
        ASSERT_NEAR(filter.covariance()(i, j), P_ref(i, j), 1e-8 * std::sqrt(P(i, i) * P(j, j)))
            << "trial " << trial << " (" << i << ", " << j << ")";
      }
    }
  }
}

TEST(MarkerFilterTest, TwoPointInitialisationGivesVelocity) {
  MarkerFilter filter;
  const Eigen::Vector3d p0(10.0, 20.0, 30.0);
  const Eigen::Vector3d v(1500.0, -600.0, 250.0);
  ASSERT_TRUE(filter.Initialize(p0, p0 + kDt * v, kDt, 1.0));
  EXPECT_LT((filter.position() - (p0 + kDt * v)).norm(), 0.1);
  // The prior (v = 0, sigma 2 m/s) pulls the difference quotient (sigma 170 mm/s) by under 1%.
  EXPECT_LT((filter.velocity() - v).norm(), 0.01 * v.norm());
  EXPECT_EQ(filter.time_since_fused_s(), 0.0);
  EXPECT_FALSE(filter.Initialize(p0, p0, 0.0, 1.0));
  EXPECT_FALSE(filter.Initialize(Eigen::Vector3d::Constant(std::nan("")), 1.0));
  EXPECT_FALSE(filter.Initialize(p0, 0.0));
}

TEST(MarkerFilterTest, UninitialisedFilterStartsFromFirstPosition) {
  MarkerFilter filter;
  EXPECT_FALSE(filter.Predict(kDt).predicted);
  Measurement nothing_useful;
  nothing_useful.AddDistance(Eigen::Vector3d::Zero(), 100.0, 1.0);
  EXPECT_FALSE(filter.Update(nothing_useful).fused());
  EXPECT_FALSE(filter.initialized());
  Measurement m;
  m.SetPosition(Eigen::Vector3d(1.0, 2.0, 3.0), 1.0);
  const UpdateSummary summary = filter.Update(m);
  EXPECT_TRUE(summary.initialized);
  EXPECT_EQ(summary.position, Fusion::kFused);
  EXPECT_TRUE(filter.initialized());
  EXPECT_EQ(filter.position(), Eigen::Vector3d(1.0, 2.0, 3.0));
  filter.Clear();
  EXPECT_FALSE(filter.initialized());
}

// Missing or broken inputs are data: reported, never fused, never fatal.
TEST(MarkerFilterTest, InvalidPartsAreReportedAndSkipped) {
  MarkerFilter filter = WithPrediction(Eigen::Vector3d(0.0, 0.0, 1000.0));
  const StateVector before = filter.state();
  Measurement m;
  m.SetPosition(Eigen::Vector3d(0.0, std::nan(""), 1000.0), 1.0);
  m.AddDistance(Eigen::Vector3d::Zero(), 1000.0, 0.0);              // zero sigma
  m.AddDistance(Eigen::Vector3d::Zero(), -5.0, 1.0);                // negative distance
  m.AddDistance(Eigen::Vector3d(0, std::nan(""), 0), 1000.0, 1.0);  // non-finite neighbour
  static_assert(kMaxDistanceConstraints == 3);
  EXPECT_FALSE(m.AddDistance(Eigen::Vector3d::Zero(), 1000.0, 1.0));  // full
  m.SetRay(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1.0);    // no direction
  const UpdateSummary summary = filter.Update(m);
  EXPECT_EQ(summary.position, Fusion::kInvalid);
  EXPECT_EQ(summary.distances[0], Fusion::kInvalid);
  EXPECT_EQ(summary.distances[1], Fusion::kInvalid);
  EXPECT_EQ(summary.distances[2], Fusion::kInvalid);
  EXPECT_EQ(summary.ray, Fusion::kInvalid);
  EXPECT_EQ(summary.rows_fused, 0);
  EXPECT_EQ(filter.state(), before);
  EXPECT_STREQ(ToString(Fusion::kInvalid), "invalid");

  EXPECT_FALSE(filter.Predict(0.0).predicted);
  EXPECT_FALSE(filter.Predict(-kDt).predicted);
  EXPECT_FALSE(filter.Predict(std::nan("")).predicted);
  EXPECT_EQ(filter.state(), before);
}

TEST(MarkerFilterTest, LostAfterConfiguredTimeWithoutData) {
  MarkerFilter::Options options;
  options.lost_after_s = 0.25;
  MarkerFilter filter(options);
  filter.Initialize(Eigen::Vector3d::Zero(), 1.0);
  for (int k = 0; k < 30; ++k) filter.Predict(kDt);
  EXPECT_NEAR(filter.time_since_fused_s(), 0.25, 1e-12);
  EXPECT_FALSE(filter.lost());  // exactly at the limit
  filter.Predict(kDt);
  EXPECT_TRUE(filter.lost());
  EXPECT_TRUE(filter.position().allFinite());
  // A distance alone is "fused" but not a position.
  Measurement m;
  m.AddDistance(Eigen::Vector3d(100.0, 0.0, 0.0), 100.0, 1.0);
  EXPECT_TRUE(filter.Update(m).fused());
  EXPECT_FALSE(filter.lost());
  EXPECT_EQ(filter.time_since_fused_s(), 0.0);
  EXPECT_GT(filter.time_since_position_s(), 0.25);
}

TEST(MarkerFilterTest, OptionsValidationNamesFieldAndRule) {
  EXPECT_TRUE(MarkerFilter::Options().IsValid(nullptr));
  struct Case {
    void (*spoil)(MarkerFilter::Options*);
    const char* expected;
  };
  const Case cases[] = {
      {[](MarkerFilter::Options* o) { o->alpha = 0.1; }, "alpha = 0.1: must be in [0.3, 1]"},
      {[](MarkerFilter::Options* o) { o->acceleration_psd = -1.0; }, "acceleration_psd = -1"},
      {[](MarkerFilter::Options* o) { o->turn_rate_psd = std::nan(""); }, "turn_rate_psd = nan"},
      {[](MarkerFilter::Options* o) { o->kappa = -9.0; }, "kappa = -9: must be"},
      {[](MarkerFilter::Options* o) { o->gate_probability = 1.0; }, "gate_probability = 1"},
      {[](MarkerFilter::Options* o) { o->initial_velocity_sigma = 0.0; },
       "initial_velocity_sigma = 0"},
      {[](MarkerFilter::Options* o) { o->lost_after_s = -1.0; }, "lost_after_s = -1"},
  };
  for (const Case& c : cases) {
    MarkerFilter::Options options;
    c.spoil(&options);
    std::string why;
    EXPECT_FALSE(options.IsValid(&why));
    EXPECT_NE(why.find(c.expected), std::string::npos) << why;
    EXPECT_THROW(MarkerFilter{options}, std::invalid_argument);
  }
}

TEST(MarkerFilterTest, GateThresholdsAreChiSquareQuantiles) {
  const MarkerFilter filter;
  EXPECT_NEAR(filter.gate_threshold(1), 15.1367, 1e-3);  // 0.9999, 1 dof
  EXPECT_NEAR(filter.gate_threshold(2), -2.0 * std::log(1e-4), 1e-9);
  EXPECT_NEAR(filter.gate_threshold(3), 21.1075, 1e-3);
}

}  // namespace
}  // namespace skel::predict
