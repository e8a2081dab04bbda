#include "core/pose/horn.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace skel::pose {
namespace {

double Det3(double a, double b, double c, double d, double e, double f, double g, double h,
            double i) {
  return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
}

// The eigenvector of Horn's N for its largest eigenvalue, after Theobald (Acta Cryst. A61, 2005):
// N is symmetric and traceless, so det(N - x I) = x^4 + c2 x^2 + c1 x + c0 with
// c2 = -tr(N^2)/2, c1 = -tr(N^3)/3, c0 = det N. Its largest root is found by Newton's method from
// the upper bound e0 = (sum w|a|^2 + sum w|b|^2)/2 (centred), from which Newton descends
// monotonically (the polynomial is increasing and convex beyond its largest root). The
// eigenvector is then the largest column of the adjugate of N - x I. False when that column is
// tiny (a repeated largest eigenvalue): the caller falls back to a full eigen decomposition.
bool DominantEigenvector(const Eigen::Matrix4d& N, double e0, Eigen::Vector4d* q) {
  const Eigen::Matrix4d N2 = N * N;
  const double c2 = -0.5 * N2.trace();
  const double c1 = -(N2.cwiseProduct(N.transpose())).sum() / 3.0;
  const double c0 = N.determinant();
  double x = e0;
  for (int iter = 0; iter < 50; ++iter) {
    const double x2 = x * x;
    const double p = (x2 + c2) * x2 + c1 * x + c0;
    const double dp = (4.0 * x2 + 2.0 * c2) * x + c1;
    if (!(dp > 0.0)) break;
    const double step = p / dp;
    x -= step;
    if (std::abs(step) <= 1e-12 * std::abs(x)) break;
  }
  const Eigen::Matrix4d M = N - x * Eigen::Matrix4d::Identity();
  // Adjugate columns: cofactors of each row of M (M is symmetric, so rows and columns agree).
  double best_norm = 0.0;
  for (int r = 0; r < 4; ++r) {
    int rows[3], k = 0;
    for (int i = 0; i < 4; ++i) {
      if (i != r) rows[k++] = i;
    }
    Eigen::Vector4d v;
    for (int c = 0; c < 4; ++c) {
      int cols[3], m = 0;
      for (int i = 0; i < 4; ++i) {
        if (i != c) cols[m++] = i;
      }
      const double minor = Det3(M(rows[0], cols[0]), M(rows[0], cols[1]), M(rows[0], cols[2]),
                                M(rows[1], cols[0]), M(rows[1], cols[1]), M(rows[1], cols[2]),
                                M(rows[2], cols[0]), M(rows[2], cols[1]), M(rows[2], cols[2]));
      v(c) = ((r + c) % 2 == 0 ? 1.0 : -1.0) * minor;
    }
    const double n = v.squaredNorm();
    if (n > best_norm) {
      best_norm = n;
      *q = v;
    }
  }
  // Relative to the scale of the cofactors (cubes of N's entries): below this the largest
  // eigenvalue is (nearly) repeated and the column carries no direction.
  const double scale = std::max(e0, 1e-300);
  if (!(best_norm > 1e-16 * scale * scale * scale * scale * scale * scale)) return false;
  *q /= std::sqrt(best_norm);
  return q->allFinite();
}

}  // namespace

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
  double current_scatter = 0.0;
  for (int i = 0; i < count; ++i) {
    const double w = weights != nullptr ? weights[i] : 1.0;
    const Eigen::Vector3d a = reference[i] - ca;
    const Eigen::Vector3d b = current[i] - cb;
    S += w * a * b.transpose();
    scatter += w * a * a.transpose();
    current_scatter += w * b.squaredNorm();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> spread;
  spread.computeDirect(scatter, Eigen::EigenvaluesOnly);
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
  Eigen::Vector4d q;
  if (!DominantEigenvector(N, 0.5 * (scatter.trace() + current_scatter), &q)) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(N);
    q = eig.eigenvectors().col(3);
  }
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
