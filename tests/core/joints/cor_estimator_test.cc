// Known-answer tests of the sequential joint centre estimator (DESIGN section 3.3). Every test
// simulates a joint with a known centre (c_A, c_B), seeded, with pose noise, and checks the
// recovery against explicit tolerances.
#include "core/joints/cor_estimator.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tests/support/alloc_counter.h"

namespace skel::joints {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

struct Poses {
  Matrix3d R_WA;
  Vector3d p_WA;
  Matrix3d R_WB;
  Vector3d p_WB;
};

Matrix3d Exp(const Vector3d& v) {
  const double angle = v.norm();
  if (angle == 0.0) return Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

class Sim {
 public:
  explicit Sim(unsigned seed) : rng_(seed) {}

  double Uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  Vector3d Normal3(double sigma) {
    std::normal_distribution<> n(0.0, sigma);
    return Vector3d(n(rng_), n(rng_), n(rng_));
  }
  Matrix3d RandomRotation() {
    std::normal_distribution<> n(0.0, 1.0);
    Eigen::Quaterniond q(n(rng_), n(rng_), n(rng_), n(rng_));
    return q.normalized().toRotationMatrix();
  }
  // A rotation by at most max_angle about a random axis (a 3-DOF ball-joint motion).
  Matrix3d RandomBallRotation(double max_angle) {
    Vector3d v;
    do {
      v = Vector3d(Uniform(-1, 1), Uniform(-1, 1), Uniform(-1, 1));
    } while (v.norm() > 1.0);
    return Exp(max_angle * v);
  }

  // Random parent pose in the world, child at relative rotation R_AB about the centre (c_A, c_B),
  // then independent noise on each pose (rotation noise in rad, position noise in mm).
  Poses Frame(const Matrix3d& R_AB, const Vector3d& c_A, const Vector3d& c_B, double rot_noise,
              double pos_noise) {
    Poses f;
    f.R_WA = RandomRotation();
    f.p_WA = Vector3d(Uniform(-800, 800), Uniform(-800, 800), Uniform(0, 1800));
    f.R_WB = f.R_WA * R_AB;
    f.p_WB = f.R_WA * c_A + f.p_WA - f.R_WB * c_B;
    f.R_WA = f.R_WA * Exp(Normal3(rot_noise));
    f.R_WB = f.R_WB * Exp(Normal3(rot_noise));
    f.p_WA += Normal3(pos_noise);
    f.p_WB += Normal3(pos_noise);
    return f;
  }

 private:
  std::mt19937 rng_;
};

CorEstimator::AddResult Add(CorEstimator& est, const Poses& f, double weight = 1.0) {
  return est.AddFrame(f.R_WA, f.p_WA, f.R_WB, f.p_WB, weight);
}

double DistanceToLine(const Vector3d& x, const Vector3d& point, const Vector3d& unit_dir) {
  const Vector3d d = x - point;
  return (d - d.dot(unit_dir) * unit_dir).norm();
}

const Vector3d kCentreA(40.0, -250.0, 15.0);  // e.g. a hip in the pelvis frame
const Vector3d kCentreB(-10.0, 180.0, 5.0);   // the same point in the thigh frame

TEST(CorEstimatorOptions, DefaultsAreValidAndBadFieldsAreNamed) {
  std::string why;
  EXPECT_TRUE(CorEstimator::Options().IsValid(&why)) << why;

  CorEstimator::Options o;
  o.forgetting_factor = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("forgetting_factor"), std::string::npos) << why;
  EXPECT_NE(why.find("(0, 1]"), std::string::npos) << why;

  o = CorEstimator::Options();
  o.hinge_ratio = 1.5;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("hinge_ratio"), std::string::npos) << why;

  o = CorEstimator::Options();
  o.unobserved_ratio = 0.5;  // above hinge_ratio
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("unobserved_ratio"), std::string::npos) << why;

  o = CorEstimator::Options();
  o.min_rotation_change_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.IsValid(nullptr));
}

// (1) Ball joint: 3-DOF relative rotations, noisy poses -> centre to < 1 mm in both frames.
TEST(CorEstimator, BallJointRecoversCentre) {
  Sim sim(1);
  CorEstimator est;
  for (int i = 0; i < 600; ++i) {
    Add(est, sim.Frame(sim.RandomBallRotation(0.9), kCentreA, kCentreB, 0.003, 0.5));
    est.Solve();
  }
  const CorEstimator::Summary& s = est.summary();
  EXPECT_TRUE(s.converged);
  EXPECT_FALSE(s.hinge_like);
  EXPECT_EQ(s.unobserved_directions, 0);
  EXPECT_GT(s.frames_added, 500);
  EXPECT_GT(s.hinge_measure, 0.1);
  EXPECT_LT((s.c_A - kCentreA).norm(), 1.0);
  EXPECT_LT((s.c_B - kCentreB).norm(), 1.0);

  // World output on a fresh noise-free frame.
  const Poses f = sim.Frame(sim.RandomBallRotation(0.9), kCentreA, kCentreB, 0.0, 0.0);
  const CorEstimator::WorldCentre w = est.Centre(f.R_WA, f.p_WA, f.R_WB, f.p_WB);
  EXPECT_TRUE(w.converged);
  EXPECT_LT((w.p_W - (f.R_WA * kCentreA + f.p_WA)).norm(), 1.0);
  EXPECT_LT(w.disagreement_mm, 2.0);
}

// (2) Hinge: rotation about one axis only -> hinge detected, axis to < 1 degree, and the chosen
// point is on the true axis (< 1 mm) and is the point of the axis nearest the prior.
TEST(CorEstimator, HingePicksPointOnAxisNearestPrior) {
  Sim sim(2);
  const Vector3d n_B = Vector3d(0.3, 0.2, 1.0).normalized();
  const Matrix3d R0 = Exp(Vector3d(0.2, -0.4, 0.3));  // knee angle zero
  const Vector3d n_A = R0 * n_B;
  // Priors off the axis (25 mm, 30 mm) and along it (40 mm, 30 mm): the nearest axis point is
  // 35 mm along the axis from kCentre.
  const Vector3d prior_A = kCentreA + 40.0 * n_A + 25.0 * n_A.unitOrthogonal();
  const Vector3d prior_B = kCentreB + 30.0 * n_B - 30.0 * n_B.unitOrthogonal();

  CorEstimator est;
  est.SetPrior(prior_A, prior_B);
  for (int i = 0; i < 600; ++i) {
    const Matrix3d R_AB = R0 * Eigen::AngleAxisd(sim.Uniform(0.0, 1.6), n_B).toRotationMatrix();
    Add(est, sim.Frame(R_AB, kCentreA, kCentreB, 0.002, 0.3));
    est.Solve();
  }
  const CorEstimator::Summary& s = est.summary();
  ASSERT_TRUE(s.hinge_like);
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.unobserved_directions, 1);
  EXPECT_LT(s.hinge_measure, 0.02);

  const double deg = 180.0 / kPi;
  EXPECT_LT(std::acos(std::min(1.0, std::abs(s.hinge_axis_A.dot(n_A)))) * deg, 1.0);
  EXPECT_LT(std::acos(std::min(1.0, std::abs(s.hinge_axis_B.dot(n_B)))) * deg, 1.0);
  EXPECT_LT(DistanceToLine(s.c_A, kCentreA, n_A), 1.0);
  EXPECT_LT(DistanceToLine(s.c_B, kCentreB, n_B), 1.0);

  // The axis is the 6D line (kCentreA + t n_A, kCentreB + t n_B); the point nearest the prior
  // minimises |c_A - prior_A|^2 + |c_B - prior_B|^2 over t.
  const double t = 0.5 * ((prior_A - kCentreA).dot(n_A) + (prior_B - kCentreB).dot(n_B));
  EXPECT_LT((s.c_A - (kCentreA + t * n_A)).norm(), 1.0);
  EXPECT_LT((s.c_B - (kCentreB + t * n_B)).norm(), 1.0);
  EXPECT_NEAR(t, 35.0, 1e-9);

  // Same data, no prior: the rule falls back to zero at first, a different point on the axis.
  CorEstimator no_prior;
  Sim sim2(2);
  for (int i = 0; i < 600; ++i) {
    const Matrix3d R_AB = R0 * Eigen::AngleAxisd(sim2.Uniform(0.0, 1.6), n_B).toRotationMatrix();
    Add(no_prior, sim2.Frame(R_AB, kCentreA, kCentreB, 0.002, 0.3));
  }
  const CorEstimator::Summary& s2 = no_prior.Solve();
  EXPECT_LT(DistanceToLine(s2.c_A, kCentreA, n_A), 1.0);
  const double t0 = 0.5 * ((-kCentreA).dot(n_A) + (-kCentreB).dot(n_B));
  EXPECT_LT((s2.c_A - (kCentreA + t0 * n_A)).norm(), 1.0);
}

// (3) Held pose: frames without relative rotation are not added; not converged until it moves.
TEST(CorEstimator, HeldPoseIsNotConvergedUntilItMoves) {
  Sim sim(3);
  CorEstimator est;
  const Matrix3d R_held = sim.RandomBallRotation(0.5);
  for (int i = 0; i < 300; ++i) {
    const CorEstimator::AddResult r =
        Add(est, sim.Frame(R_held, kCentreA, kCentreB, 0.002, 0.5));  // noise << 0.05 rad gate
    EXPECT_EQ(r, i == 0 ? CorEstimator::AddResult::kAdded
                        : CorEstimator::AddResult::kSkippedSmallRotation);
    est.Solve();
  }
  EXPECT_EQ(est.summary().frames_added, 1);
  EXPECT_FALSE(est.summary().converged);
  EXPECT_FALSE(est.summary().hinge_like);
  EXPECT_EQ(est.summary().unobserved_directions, 3);
  EXPECT_FALSE(
      est.Centre(Matrix3d::Identity(), Vector3d::Zero(), Matrix3d::Identity(), Vector3d::Zero())
          .converged);

  for (int i = 0; i < 300; ++i) {
    Add(est, sim.Frame(sim.RandomBallRotation(0.9), kCentreA, kCentreB, 0.002, 0.5));
    est.Solve();
  }
  EXPECT_TRUE(est.summary().converged);
  EXPECT_LT((est.summary().c_A - kCentreA).norm(), 1.0);
  EXPECT_LT((est.summary().c_B - kCentreB).norm(), 1.0);
}

// (4) Forgetting: after a marker-set swap moves the centre in both local frames, lambda < 1
// follows the new centre; lambda = 1 stays stuck between the two.
TEST(CorEstimator, ForgettingFollowsAChangedCentre) {
  const Vector3d new_A = kCentreA + Vector3d(25.0, -15.0, 30.0);
  const Vector3d new_B = kCentreB + Vector3d(-20.0, 10.0, 15.0);
  auto run = [&](double lambda) {
    CorEstimator::Options o;
    o.forgetting_factor = lambda;
    CorEstimator est(o);
    Sim sim(4);
    for (int i = 0; i < 400; ++i) {
      Add(est, sim.Frame(sim.RandomBallRotation(0.9), kCentreA, kCentreB, 0.001, 0.2));
      est.Solve();
    }
    for (int i = 0; i < 400; ++i) {
      Add(est, sim.Frame(sim.RandomBallRotation(0.9), new_A, new_B, 0.001, 0.2));
      est.Solve();
    }
    return est.summary();
  };
  const CorEstimator::Summary forgetting = run(0.95);
  EXPECT_TRUE(forgetting.converged);
  EXPECT_LT((forgetting.c_A - new_A).norm(), 1.0);
  EXPECT_LT((forgetting.c_B - new_B).norm(), 1.0);

  const CorEstimator::Summary remembering = run(1.0);
  EXPECT_GT((remembering.c_A - new_A).norm(), 5.0);
}

// (5) Weights: weight 0 (and rejected input) changes nothing; a low weight limits an outlier.
TEST(CorEstimator, ZeroWeightChangesNothing) {
  Sim sim(5);
  CorEstimator est;
  for (int i = 0; i < 100; ++i) {
    Add(est, sim.Frame(sim.RandomBallRotation(0.9), kCentreA, kCentreB, 0.002, 0.5));
  }
  const CorEstimator::Summary before = est.Solve();

  // A wild frame: the centre 200 mm away.
  const Poses wild =
      sim.Frame(sim.RandomBallRotation(0.9), kCentreA + Vector3d(200, 0, 0), kCentreB, 0.0, 0.0);
  EXPECT_EQ(Add(est, wild, 0.0), CorEstimator::AddResult::kSkippedZeroWeight);
  EXPECT_EQ(Add(est, wild, 1.5), CorEstimator::AddResult::kRejected);
  EXPECT_EQ(Add(est, wild, -0.1), CorEstimator::AddResult::kRejected);
  EXPECT_EQ(Add(est, wild, std::numeric_limits<double>::quiet_NaN()),
            CorEstimator::AddResult::kRejected);
  Poses nan_pose = wild;
  nan_pose.p_WB.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(Add(est, nan_pose, 1.0), CorEstimator::AddResult::kRejected);

  const CorEstimator::Summary after = est.Solve();
  EXPECT_EQ(after.frames_added, before.frames_added);
  EXPECT_EQ(after.smallest_eigenvalue, before.smallest_eigenvalue);
  EXPECT_EQ(after.largest_eigenvalue, before.largest_eigenvalue);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(after.c_A(k), before.c_A(k));
    EXPECT_EQ(after.c_B(k), before.c_B(k));
  }

  // The same outlier at weight 0.01 moves the estimate about 100 times less than at weight 1.
  CorEstimator low = est;
  CorEstimator full = est;
  ASSERT_EQ(Add(low, wild, 0.01), CorEstimator::AddResult::kAdded);
  ASSERT_EQ(Add(full, wild, 1.0), CorEstimator::AddResult::kAdded);
  const double moved_low = (low.Solve().c_A - before.c_A).norm();
  const double moved_full = (full.Solve().c_A - before.c_A).norm();
  EXPECT_GT(moved_full, 0.5);
  EXPECT_LT(moved_low, 0.02 * moved_full);
}

TEST(CorEstimator, ResetForgetsEverything) {
  Sim sim(6);
  CorEstimator est;
  est.SetPrior(kCentreA, kCentreB);
  for (int i = 0; i < 50; ++i) {
    Add(est, sim.Frame(sim.RandomBallRotation(0.9), kCentreA, kCentreB, 0.002, 0.5));
  }
  ASSERT_TRUE(est.Solve().converged);
  est.Reset();
  const CorEstimator::Summary& s = est.Solve();
  EXPECT_EQ(s.frames_added, 0);
  EXPECT_FALSE(s.converged);
  EXPECT_EQ(s.c_A, Vector3d::Zero());
}

// (6) Sphere fit: noisy markers on a 100-degree cap about a centre in A's frame.
TEST(CorEstimatorSphere, RecoversCentreAndRadiusOnACap) {
  Sim sim(7);
  const Vector3d centre_A(20.0, -30.0, 250.0);
  const double radius = 120.0;
  const Vector3d cap_axis = Vector3d(0.2, -0.1, -1.0).normalized();
  CorEstimator est;
  int added = 0;
  for (int i = 0; i < 2000; ++i) {
    Vector3d d;
    do {
      d = sim.Normal3(1.0).normalized();
    } while (d.dot(cap_axis) < std::cos(50.0 * kPi / 180.0));
    const Matrix3d R_WA = sim.RandomRotation();
    const Vector3d p_WA(sim.Uniform(-800, 800), sim.Uniform(-800, 800), sim.Uniform(0, 1800));
    const Vector3d p_WM = R_WA * (centre_A + radius * d) + p_WA + sim.Normal3(0.3);
    if (est.AddPoint(R_WA, p_WA, p_WM, 1.0) == CorEstimator::AddResult::kAdded) ++added;
  }
  const CorEstimator::SphereSummary& s = est.SolveSphere();
  EXPECT_EQ(s.points_added, added);
  EXPECT_GT(added, 1500);
  EXPECT_TRUE(s.converged);
  EXPECT_LT((s.c_A - centre_A).norm(), 1.0);
  EXPECT_NEAR(s.radius_mm, radius, 0.5);
}

// Points on one circle (the marker of a hinge) leave the centre free along the circle's normal:
// not converged.
TEST(CorEstimatorSphere, CircleIsNotConverged) {
  Sim sim(8);
  CorEstimator est;
  for (int i = 0; i < 500; ++i) {
    const double a = sim.Uniform(0.0, 1.5);
    const Vector3d p_AM(100.0 * std::cos(a), 100.0 * std::sin(a), 40.0);
    est.AddPoint(Matrix3d::Identity(), Vector3d::Zero(), p_AM, 1.0);
  }
  const CorEstimator::SphereSummary& s = est.SolveSphere();
  EXPECT_FALSE(s.converged);
  EXPECT_LT(s.smallest_eigenvalue_mm2, 1e-6);
  // In the plane of the circle the centre is still right.
  EXPECT_NEAR(s.c_A.x(), 0.0, 1e-6);
  EXPECT_NEAR(s.c_A.y(), 0.0, 1e-6);
}

// (7) The hot path allocates nothing.
TEST(CorEstimator, HotPathDoesNotAllocate) {
  Sim sim(9);
  std::vector<Poses> frames;
  frames.reserve(5000);
  for (int i = 0; i < 5000; ++i) {
    frames.push_back(sim.Frame(sim.RandomBallRotation(0.9), kCentreA, kCentreB, 0.003, 0.5));
  }
  CorEstimator::Options o;
  o.forgetting_factor = 0.99;
  CorEstimator est(o);
  est.SetPrior(kCentreA, kCentreB);
  double sink = 0.0;

  skel::testing::AllocationCounter counter;
  for (const Poses& f : frames) {
    Add(est, f, 0.8);
    est.Solve();
    sink += est.Centre(f.R_WA, f.p_WA, f.R_WB, f.p_WB).disagreement_mm;
    est.AddPoint(f.R_WA, f.p_WA, f.p_WB, 1.0);
    est.SolveSphere();
  }
  est.Reset();
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(sink, 0.0);
  // Under AddressSanitizer, which owns malloc, only operator new is counted.
  if (!skel::testing::CountsMalloc()) {
    std::printf("note: sanitizer build, only operator new was counted (not Eigen's malloc)\n");
  }
}

}  // namespace
}  // namespace skel::joints
