#include "core/pose/horn.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

namespace skel::pose {
namespace {

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

TEST(Horn, RecoversSeededRigidMotionsExactly) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-300.0, 300.0);
  int solved = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int count = 3 + trial % 14;
    const Eigen::Matrix3d R = RandomRotation(rng);
    const Eigen::Vector3d t(u(rng) * 10, u(rng) * 10, u(rng) * 10);
    Eigen::Vector3d a[kMaxHornPoints], b[kMaxHornPoints];
    for (int i = 0; i < count; ++i) {
      a[i] = Eigen::Vector3d(u(rng), u(rng), u(rng));
      b[i] = R * a[i] + t;
    }
    const HornResult r = AbsoluteOrientation(a, b, nullptr, count);
    if (!r.ok) {
      // Only a nearly collinear draw may be refused.
      ASSERT_LT(r.spread_mm2, HornOptions{}.min_spread_mm2) << trial;
      continue;
    }
    ASSERT_LT((r.R_CA - R).norm(), 1e-9) << trial;
    ASSERT_LT((r.t - t).norm(), 1e-6) << trial;
    ASSERT_LT(r.rms_residual_mm, 1e-6) << trial;
    ASSERT_NEAR(r.R_CA.determinant(), 1.0, 1e-12);
    ++solved;
  }
  EXPECT_GT(solved, 1990);  // only a rare three-point draw is nearly collinear
}

TEST(Horn, NoiseShowsInTheResidualAndWeightsSilenceOutliers) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Matrix3d R = RandomRotation(rng);
  const Eigen::Vector3d t(10, 20, 30);
  Eigen::Vector3d a[8], b[8];
  double w[8];
  for (int i = 0; i < 8; ++i) {
    a[i] = Eigen::Vector3d(u(rng), u(rng), u(rng));
    b[i] = R * a[i] + t + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    w[i] = 1.0;
  }
  const HornResult noisy = AbsoluteOrientation(a, b, w, 8);
  ASSERT_TRUE(noisy.ok);
  EXPECT_GT(noisy.rms_residual_mm, 0.5);
  EXPECT_LT(noisy.rms_residual_mm, 3.0);
  // A 100 mm outlier with weight 0 changes nothing.
  b[7] += Eigen::Vector3d(100, 0, 0);
  w[7] = 0.0;
  const HornResult weighted = AbsoluteOrientation(a, b, w, 8);
  const HornResult without = AbsoluteOrientation(a, b, nullptr, 7);
  EXPECT_LT((weighted.R_CA - without.R_CA).norm(), 1e-12);
  EXPECT_LT((weighted.t - without.t).norm(), 1e-9);
}

// Thousands of seeded noisy, weighted cases against an independent solution: the weighted
// Kabsch rotation from the SVD of the cross-covariance (with the reflection fix).
TEST(Horn, NoisyWeightedCasesMatchTheSvdSolution) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-150.0, 150.0);
  std::uniform_real_distribution<double> weight(0.05, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const int count = 3 + trial % 14;
    const double sigma = 0.5 * (trial % 7);  // 0 to 3 mm
    const bool weighted = trial % 2 == 1;
    const Eigen::Matrix3d R = RandomRotation(rng);
    const Eigen::Vector3d t(u(rng), u(rng), u(rng));
    Eigen::Vector3d a[kMaxHornPoints], b[kMaxHornPoints];
    double w[kMaxHornPoints];
    for (int i = 0; i < count; ++i) {
      a[i] = Eigen::Vector3d(u(rng), u(rng), u(rng));
      b[i] = R * a[i] + t + sigma * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      w[i] = weighted ? weight(rng) : 1.0;
    }
    const HornResult r = AbsoluteOrientation(a, b, w, count);
    if (!r.ok) {
      ASSERT_LT(r.spread_mm2, HornOptions{}.min_spread_mm2) << trial;
      continue;
    }
    double total = 0.0;
    Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
    for (int i = 0; i < count; ++i) {
      total += w[i];
      ca += w[i] * a[i];
      cb += w[i] * b[i];
    }
    ca /= total;
    cb /= total;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (int i = 0; i < count; ++i) H += w[i] * (a[i] - ca) * (b[i] - cb).transpose();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    // Skip draws whose optimum is (nearly) not unique: the two smallest singular values of a
    // coplanar set with a reflection ambiguity, or a near-degenerate cross-covariance.
    const Eigen::Vector3d sv = svd.singularValues();
    if (sv(1) < 1e-3 * sv(0)) continue;
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Eigen::Matrix3d kabsch = svd.matrixV() * D * svd.matrixU().transpose();
    ASSERT_LT((r.R_CA - kabsch).norm(), 1e-7) << "trial " << trial << " points " << count;
    ASSERT_LT((r.t - (cb - kabsch * ca)).norm(), 1e-5) << trial;
    ASSERT_NEAR(r.R_CA.determinant(), 1.0, 1e-12);
    // And the residual is the noise's size.
    ASSERT_LT(r.rms_residual_mm, 3.0 * sigma + 1e-6) << trial;
    ++compared;
  }
  EXPECT_GT(compared, 3900);
}

TEST(Horn, RejectsDegenerateReferences) {
  Eigen::Vector3d a[3] = {{0, 0, 0}, {100, 0, 0}, {200, 0.5, 0}};  // collinear within 0.5 mm
  Eigen::Vector3d b[3] = {{0, 0, 0}, {0, 100, 0}, {0, 200, 0}};
  EXPECT_FALSE(AbsoluteOrientation(a, b, nullptr, 3).ok);
  EXPECT_FALSE(AbsoluteOrientation(a, b, nullptr, 2).ok);
  a[2] = {0, 100, 0};
  EXPECT_TRUE(AbsoluteOrientation(a, b, nullptr, 3).ok);
  const double zero[3] = {0, 0, 0};
  EXPECT_FALSE(AbsoluteOrientation(a, b, zero, 3).ok);
}

TEST(Horn, TwoPointTransferTurnsTheLineOntoTheLine) {
  const Eigen::Vector3d a0(0, 0, 0), a1(100, 0, 0), b0(50, 50, 0), b1(50, 150, 0);
  const HornResult r = TwoPointTransfer(a0, a1, b0, b1);
  ASSERT_TRUE(r.ok);
  EXPECT_LT((r.Apply(a0) - b0).norm(), 1e-9);
  EXPECT_LT((r.Apply(a1) - b1).norm(), 1e-9);
  // The smallest rotation: a point off the line, perpendicular to both directions, stays put
  // relative to the line (rotation about z by 90 degrees here).
  EXPECT_LT((r.Apply(Eigen::Vector3d(0, 0, 30)) - Eigen::Vector3d(50, 50, 30)).norm(), 1e-9);
  EXPECT_FALSE(TwoPointTransfer(a0, a0, b0, b1).ok);
}

}  // namespace
}  // namespace skel::pose
