// Absolute orientation: the rotation and translation that best map one point set onto another,
// by Horn's closed-form unit-quaternion method (J. Opt. Soc. Am. A 4(4), 1987), weighted.
//
// Given reference points a_i and current points b_i with weights w_i >= 0, Horn finds R, t that
// minimise sum w_i |R a_i + t - b_i|^2: t maps the weighted centroids onto each other and R is the
// unit quaternion that is the eigenvector of Horn's symmetric 4x4 matrix N with the largest
// eigenvalue. Real-time safe: fixed-size Eigen, no allocation, no exceptions.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace skel::pose {

inline constexpr int kMaxHornPoints = 16;

struct HornResult {
  bool ok = false;  // false: fewer than 3 points, zero weight, or the reference is degenerate
  Eigen::Matrix3d R_CA = Eigen::Matrix3d::Identity();  // rotates reference (A) into current (C)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double rms_residual_mm = 0.0;  // weighted RMS of |R a_i + t - b_i|
  // Second-largest eigenvalue of the weighted reference scatter, per unit weight (mm^2): small
  // means the reference points are nearly collinear and the rotation about their line is
  // undetermined.
  double spread_mm2 = 0.0;

  [[nodiscard]] Eigen::Vector3d Apply(const Eigen::Vector3d& a) const { return R_CA * a + t; }
};

struct HornOptions {
  // References whose second scatter eigenvalue is below this (mm^2) count as collinear.
  double min_spread_mm2 = 25.0;
};

// `count` points (at most kMaxHornPoints; more are ignored). Weights may be null (all 1).
HornResult AbsoluteOrientation(const Eigen::Vector3d* reference, const Eigen::Vector3d* current,
                               const double* weights, int count, const HornOptions& options = {});

// The smallest rotation taking direction a onto direction b (both nonzero), with the translation
// that maps the midpoint of (a0, a1) onto that of (b0, b1): the rigid fill from two markers.
HornResult TwoPointTransfer(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                            const Eigen::Vector3d& b0, const Eigen::Vector3d& b1);

}  // namespace skel::pose
