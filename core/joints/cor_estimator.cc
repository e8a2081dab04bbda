#include "core/joints/cor_estimator.h"

#include <cassert>
#include <cmath>
#include <sstream>

namespace skel::joints {
namespace {

// Rotation angle of a rotation matrix, accurate near 0 and pi: atan2(|vee(R - R^T)| / 2,
// (tr R - 1) / 2) instead of acos, whose derivative blows up at small angles.
double RotationAngle(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d axis_sin(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * axis_sin.norm(), 0.5 * (R.trace() - 1.0));
}

bool WeightOk(double weight) { return std::isfinite(weight) && weight >= 0.0 && weight <= 1.0; }

// Unit vector with a deterministic sign (largest-magnitude component positive), so a reported
// axis does not flip between frames as the eigen solver's sign choice changes.
Eigen::Vector3d CanonicalAxis(const Eigen::Vector3d& v) {
  const double n = v.norm();
  if (!(n > 0.0)) return Eigen::Vector3d::Zero();
  Eigen::Index i = 0;
  v.cwiseAbs().maxCoeff(&i);
  return (v(i) < 0.0 ? -v : v) / n;
}

}  // namespace

bool CorEstimator::Options::IsValid(std::string* why) const {
  std::ostringstream msg;
  if (!(min_rotation_change_rad >= 0.0) || !std::isfinite(min_rotation_change_rad)) {
    msg << "min_rotation_change_rad = " << min_rotation_change_rad << ": must be finite and >= 0";
  } else if (!(forgetting_factor > 0.0 && forgetting_factor <= 1.0)) {
    msg << "forgetting_factor = " << forgetting_factor << ": must be in (0, 1]";
  } else if (!(min_eigenvalue > 0.0) || !std::isfinite(min_eigenvalue)) {
    msg << "min_eigenvalue = " << min_eigenvalue << ": must be finite and > 0";
  } else if (!(min_weak_eigenvalue > 0.0 && min_weak_eigenvalue <= min_eigenvalue)) {
    msg << "min_weak_eigenvalue = " << min_weak_eigenvalue
        << ": must be in (0, min_eigenvalue = " << min_eigenvalue << "]";
  } else if (!(hinge_ratio > 0.0 && hinge_ratio < 1.0)) {
    msg << "hinge_ratio = " << hinge_ratio << ": must be in (0, 1)";
  } else if (!(unobserved_ratio > 0.0 && unobserved_ratio < hinge_ratio)) {
    msg << "unobserved_ratio = " << unobserved_ratio
        << ": must be in (0, hinge_ratio = " << hinge_ratio << ")";
  } else if (!(min_point_spacing_mm >= 0.0) || !std::isfinite(min_point_spacing_mm)) {
    msg << "min_point_spacing_mm = " << min_point_spacing_mm << ": must be finite and >= 0";
  } else if (!(sphere_min_eigenvalue_mm2 > 0.0) || !std::isfinite(sphere_min_eigenvalue_mm2)) {
    msg << "sphere_min_eigenvalue_mm2 = " << sphere_min_eigenvalue_mm2
        << ": must be finite and > 0";
  } else {
    return true;
  }
  if (why != nullptr) *why = "CorEstimator::Options::" + msg.str();
  return false;
}

CorEstimator::CorEstimator() : CorEstimator(Options()) {}

CorEstimator::CorEstimator(const Options& options) : options_(options) {
  assert(options_.IsValid(nullptr));
}

CorEstimator::AddResult CorEstimator::AddFrame(const Eigen::Matrix3d& R_WA,
                                               const Eigen::Vector3d& p_WA,
                                               const Eigen::Matrix3d& R_WB,
                                               const Eigen::Vector3d& p_WB, double weight) {
  if (!WeightOk(weight) || !R_WA.allFinite() || !p_WA.allFinite() || !R_WB.allFinite() ||
      !p_WB.allFinite()) {
    return AddResult::kRejected;
  }
  if (weight == 0.0) return AddResult::kSkippedZeroWeight;

  const Eigen::Matrix3d R_AB = R_WA.transpose() * R_WB;
  if (frames_added_ > 0 &&
      RotationAngle(last_R_AB_.transpose() * R_AB) < options_.min_rotation_change_rad) {
    return AddResult::kSkippedSmallRotation;
  }

  // Row block J = [R_WA, -R_WB], b = p_WB - p_WA. J^T J = [[I, -R_AB], [-R_AB^T, I]] for proper
  // rotations; computing it from R_AB keeps N exactly symmetric.
  const Eigen::Vector3d b = p_WB - p_WA;
  Matrix6d JtJ;
  JtJ.topLeftCorner<3, 3>().setIdentity();
  JtJ.bottomRightCorner<3, 3>().setIdentity();
  JtJ.topRightCorner<3, 3>() = -R_AB;
  JtJ.bottomLeftCorner<3, 3>() = -R_AB.transpose();
  Vector6d Jtb;
  Jtb.head<3>() = R_WA.transpose() * b;
  Jtb.tail<3>() = -(R_WB.transpose() * b);

  const double lambda = options_.forgetting_factor;
  normal_ = lambda * normal_ + weight * JtJ;
  rhs_ = lambda * rhs_ + weight * Jtb;
  last_R_AB_ = R_AB;
  ++frames_added_;
  return AddResult::kAdded;
}

const CorEstimator::Summary& CorEstimator::Solve() {
  Summary& s = summary_;
  s.frames_added = frames_added_;
  s.hinge_like = false;
  s.hinge_axis_A.setZero();
  s.hinge_axis_B.setZero();
  if (frames_added_ == 0) {
    s = Summary();
    return s;
  }

  eigen_.compute(normal_, Eigen::ComputeEigenvectors);
  const Vector6d& l = eigen_.eigenvalues();  // ascending
  const Matrix6d& V = eigen_.eigenvectors();
  s.smallest_eigenvalue = l(0);
  s.second_eigenvalue = l(1);
  s.largest_eigenvalue = l(5);
  s.hinge_measure = l(1) > 0.0 ? l(0) / l(1) : 0.0;

  // Numerically zero directions first; then, if exactly the weakest one stands out (a
  // near-hinge), that one too.
  const double zero_floor = options_.unobserved_ratio * l(5);
  int first_observed = 0;
  while (first_observed < 6 && l(first_observed) <= zero_floor) ++first_observed;
  // The weakest direction is also left to the prior while it is weaker than min_weak_eigenvalue
  // and the other five are strong: motion about one axis so far (a near-hinge for now). It is
  // taken from the data as soon as the motion determines it even roughly: a prior off by tens of
  // millimetres along it (a foot's centroid is far ahead of the ankle) is worse than the data.
  const bool weak_axis = l(0) < options_.min_weak_eigenvalue && l(1) >= options_.min_eigenvalue;
  if (first_observed <= 1 && l(1) > zero_floor &&
      (l(0) < options_.hinge_ratio * l(1) || weak_axis)) {
    s.hinge_like = true;
    first_observed = 1;
    // Null vector of an exact hinge is (n_A, n_B) / sqrt(2).
    s.hinge_axis_A = CanonicalAxis(V.col(0).head<3>());
    s.hinge_axis_B = CanonicalAxis(V.col(0).tail<3>());
  }
  s.unobserved_directions = first_observed;

  // x = x0 + P_obs N^+ (g - N x0), written as the data's solution in the observed directions
  // plus the prior's components in the unobserved ones (the same thing, since the observed
  // directions are eigenvectors). This form makes a fully observed solution independent of x0
  // to the last bit, so Solve is repeatable whatever the previous estimate was.
  const Vector6d x0 = has_prior_ ? prior_ : (has_converged_ ? last_converged_ : Vector6d::Zero());
  Vector6d x = Vector6d::Zero();
  for (int i = 0; i < 6; ++i) {
    const double component = i < first_observed ? V.col(i).dot(x0) : V.col(i).dot(rhs_) / l(i);
    x += component * V.col(i);
  }
  s.c_A = x.head<3>();
  s.c_B = x.tail<3>();

  s.condition = first_observed < 6 ? l(5) / l(first_observed) : 0.0;
  // At most the hinge direction may be unobserved, and every observed direction must be strong.
  // The weakest direction may be weak (min_weak_eigenvalue) or, hinge-like, from the prior.
  s.converged = first_observed <= 1 && l(1) >= options_.min_eigenvalue &&
                (first_observed == 1 || l(0) >= options_.min_weak_eigenvalue);
  if (s.converged) {
    last_converged_ = x;
    has_converged_ = true;
  }
  return s;
}

CorEstimator::WorldCentre CorEstimator::Centre(const Eigen::Matrix3d& R_WA,
                                               const Eigen::Vector3d& p_WA,
                                               const Eigen::Matrix3d& R_WB,
                                               const Eigen::Vector3d& p_WB) const {
  const Eigen::Vector3d from_A = R_WA * summary_.c_A + p_WA;
  const Eigen::Vector3d from_B = R_WB * summary_.c_B + p_WB;
  WorldCentre out;
  out.p_W = 0.5 * (from_A + from_B);
  out.disagreement_mm = (from_A - from_B).norm();
  out.converged = summary_.converged;
  return out;
}

void CorEstimator::SetPrior(const Eigen::Vector3d& c_A0, const Eigen::Vector3d& c_B0) {
  prior_.head<3>() = c_A0;
  prior_.tail<3>() = c_B0;
  has_prior_ = true;
}

CorEstimator::AddResult CorEstimator::AddPoint(const Eigen::Matrix3d& R_WA,
                                               const Eigen::Vector3d& p_WA,
                                               const Eigen::Vector3d& p_WM, double weight) {
  if (!WeightOk(weight) || !R_WA.allFinite() || !p_WA.allFinite() || !p_WM.allFinite()) {
    return AddResult::kRejected;
  }
  if (weight == 0.0) return AddResult::kSkippedZeroWeight;
  const Eigen::Vector3d p = R_WA.transpose() * (p_WM - p_WA);
  if (sphere_.points_added > 0 && (p - last_point_A_).norm() < options_.min_point_spacing_mm) {
    return AddResult::kSkippedSmallRotation;
  }
  const double lambda = options_.forgetting_factor;
  const double p2 = p.squaredNorm();
  s_w_ = lambda * s_w_ + weight;
  s_p_ = lambda * s_p_ + weight * p;
  s_ppT_ = lambda * s_ppT_ + weight * p * p.transpose();
  s_p2p_ = lambda * s_p2p_ + weight * p2 * p;
  s_p2_ = lambda * s_p2_ + weight * p2;
  last_point_A_ = p;
  ++sphere_.points_added;
  return AddResult::kAdded;
}

// Algebraic sphere fit: |p|^2 = 2 c.p + d with d = r^2 - |c|^2, linear in (c, d): a 4x4 normal
// system. Eliminating d (its normal equation says d = mean|p|^2 - 2 c.mean p) leaves the
// centred 3x3 system of Gamage & Lasenby,
//     C c = 1/2 * mean(|p|^2 (p - mean p)),   C = weighted covariance of the points,
// which is better conditioned than the raw 4x4 (no |p|^2 ~ 1e5 mm^2 next to 1's). Directions in
// which the points have no spread (all points on one circle: a hinge) are unobserved and keep the
// previous centre (zero at first).
const CorEstimator::SphereSummary& CorEstimator::SolveSphere() {
  SphereSummary& s = sphere_;
  if (s.points_added == 0 || !(s_w_ > 0.0)) {
    const int n = s.points_added;
    s = SphereSummary();
    s.points_added = n;
    return s;
  }
  const double inv_w = 1.0 / s_w_;
  const Eigen::Vector3d mean = s_p_ * inv_w;
  const Eigen::Matrix3d C = s_ppT_ * inv_w - mean * mean.transpose();
  const double mean_p2 = s_p2_ * inv_w;
  const Eigen::Vector3d h = 0.5 * (s_p2p_ * inv_w - mean_p2 * mean);

  sphere_eigen_.compute(C, Eigen::ComputeEigenvectors);
  const Eigen::Vector3d& l = sphere_eigen_.eigenvalues();
  const Eigen::Matrix3d& V = sphere_eigen_.eigenvectors();
  s.smallest_eigenvalue_mm2 = l(0);
  const double floor = options_.unobserved_ratio * l(2);
  const Eigen::Vector3d c0 = s.c_A;  // previous centre, for the unobserved directions
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  int observed = 0;
  for (int i = 0; i < 3; ++i) {
    const bool is_observed = l(i) > floor && l(i) > 0.0;
    c += (is_observed ? V.col(i).dot(h) / l(i) : V.col(i).dot(c0)) * V.col(i);
    observed += is_observed ? 1 : 0;
  }
  s.c_A = c;
  const double r2 = mean_p2 - 2.0 * c.dot(mean) + c.squaredNorm();
  s.radius_mm = r2 > 0.0 ? std::sqrt(r2) : 0.0;
  s.converged = observed == 3 && l(0) >= options_.sphere_min_eigenvalue_mm2;
  return s;
}

void CorEstimator::Reset() {
  normal_.setZero();
  rhs_.setZero();
  frames_added_ = 0;
  last_R_AB_.setIdentity();
  prior_.setZero();
  has_prior_ = false;
  last_converged_.setZero();
  has_converged_ = false;
  summary_ = Summary();
  s_w_ = 0.0;
  s_p_.setZero();
  s_ppT_.setZero();
  s_p2p_.setZero();
  s_p2_ = 0.0;
  last_point_A_.setZero();
  sphere_ = SphereSummary();
}

}  // namespace skel::joints
