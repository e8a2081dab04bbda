#include "core/pose/horn.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace skel::pose {

HornResult AbsoluteOrientation(const Eigen::Vector3d* reference, const Eigen::Vector3d* current,
                               const double* weights, int count, const HornOptions& options) {
  HornResult result;
  count = std::min(count, kMaxHornPoints);
  if (count < 3) return result;
  double total = 0.0;
  Eigen::Vector3d ca = Eigen::Vector3d::Zero();
  Eigen::Vector3d cb = Eigen::Vector3d::Zero();
  for (int i = 0; i < count; ++i) {
    const double w = weights != nullptr ? weights[i] : 1.0;
    if (!(w >= 0.0)) return result;
    total += w;
    ca += w * reference[i];
    cb += w * current[i];
  }
  if (!(total > 0.0)) return result;
  ca /= total;
  cb /= total;

  // Cross-covariance S = sum w (a - ca)(b - cb)^T and the reference scatter.
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int i = 0; i < count; ++i) {
    const double w = weights != nullptr ? weights[i] : 1.0;
    const Eigen::Vector3d a = reference[i] - ca;
    S += w * a * (current[i] - cb).transpose();
    scatter += w * a * a.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> spread(scatter, Eigen::EigenvaluesOnly);
  result.spread_mm2 = spread.eigenvalues()(1) / total;  // ascending: (1) is the middle one
  if (!(result.spread_mm2 >= options.min_spread_mm2)) return result;

  // Horn's N matrix; the optimal quaternion is its dominant eigenvector.
  const double sxx = S(0, 0), sxy = S(0, 1), sxz = S(0, 2);
  const double syx = S(1, 0), syy = S(1, 1), syz = S(1, 2);
  const double szx = S(2, 0), szy = S(2, 1), szz = S(2, 2);
  Eigen::Matrix4d N;
  N << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,  //
      syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,   //
      szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,  //
      sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(N);
  const Eigen::Vector4d q = eig.eigenvectors().col(3);
  const Eigen::Quaterniond rotation(q(0), q(1), q(2), q(3));
  result.R_CA = rotation.normalized().toRotationMatrix();
  result.t = cb - result.R_CA * ca;

  double sum = 0.0;
  for (int i = 0; i < count; ++i) {
    const double w = weights != nullptr ? weights[i] : 1.0;
    sum += w * (result.Apply(reference[i]) - current[i]).squaredNorm();
  }
  result.rms_residual_mm = std::sqrt(sum / total);
  result.ok = std::isfinite(result.rms_residual_mm);
  return result;
}

HornResult TwoPointTransfer(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                            const Eigen::Vector3d& b0, const Eigen::Vector3d& b1) {
  HornResult result;
  const Eigen::Vector3d da = a1 - a0;
  const Eigen::Vector3d db = b1 - b0;
  if (!(da.norm() > 1e-9) || !(db.norm() > 1e-9)) return result;
  result.R_CA = Eigen::Quaterniond::FromTwoVectors(da, db).toRotationMatrix();
  result.t = 0.5 * (b0 + b1) - result.R_CA * (0.5 * (a0 + a1));
  const double e0 = (result.Apply(a0) - b0).squaredNorm();
  const double e1 = (result.Apply(a1) - b1).squaredNorm();
  result.rms_residual_mm = std::sqrt(0.5 * (e0 + e1));
  result.ok = std::isfinite(result.rms_residual_mm);
  return result;
}

}  // namespace skel::pose
