#include "core/predict/internal/stacked_measurement.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cmath>

#include "core/predict/internal/small_cholesky.h"

namespace skel::predict::internal {
namespace {

bool IsPositiveFinite(double value) { return std::isfinite(value) && value > 0.0; }

}  // namespace

void BuildStackedMeasurement(const Measurement& m, StackedMeasurement* stacked,
                             UpdateSummary* summary) {
  StackedMeasurement& s = *stacked;
  s.H.resize(kMaxMeasurementRows, 3);
  s.offset.resize(kMaxMeasurementRows);
  s.target.resize(kMaxMeasurementRows);
  s.variance.resize(kMaxMeasurementRows);
  int row = 0;
  if (m.has_position) {
    if (m.p_WM.allFinite() && IsPositiveFinite(m.position_sigma_mm)) {
      s.position_row = row;
      s.H.middleRows<3>(row).setIdentity();
      s.offset.segment<3>(row).setZero();
      s.target.segment<3>(row) = m.p_WM;
      s.variance.segment<3>(row).setConstant(m.position_sigma_mm * m.position_sigma_mm);
      row += 3;
    } else {
      summary->position = Fusion::kInvalid;
    }
  }
  if (m.has_ray) {
    const RayConstraint& c = m.ray;
    const double length = c.u_W.norm();
    if (c.p_WO.allFinite() && std::isfinite(length) && length > 1e-12 &&
        IsPositiveFinite(c.sigma_mm)) {
      // An orthonormal basis (e1, e2) of the plane normal to u: cross u with the world axis
      // least aligned with it, which is well conditioned for every u. The rows are the
      // components of p - p_WO in that plane, with target 0.
      const Eigen::Vector3d u = c.u_W / length;
      Eigen::Index axis = 0;
      u.cwiseAbs().minCoeff(&axis);
      const Eigen::Vector3d e1 = u.cross(Eigen::Vector3d::Unit(axis)).normalized();
      const Eigen::Vector3d e2 = u.cross(e1);
      s.ray_row = row;
      s.H.row(row) = e1.transpose();
      s.H.row(row + 1) = e2.transpose();
      s.offset(row) = e1.dot(c.p_WO);
      s.offset(row + 1) = e2.dot(c.p_WO);
      s.target.segment<2>(row).setZero();
      s.variance.segment<2>(row).setConstant(c.sigma_mm * c.sigma_mm);
      row += 2;
    } else {
      summary->ray = Fusion::kInvalid;
    }
  }
  s.linear_rows = row;
  assert(m.distance_count >= 0 && m.distance_count <= kMaxDistanceConstraints);
  const int distance_count = std::clamp(m.distance_count, 0, kMaxDistanceConstraints);
  for (int k = 0; k < distance_count; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const DistanceConstraint& c = m.distances[uk];
    if (!c.p_WN.allFinite() || !std::isfinite(c.distance_mm) || c.distance_mm < 0.0 ||
        !IsPositiveFinite(c.sigma_mm)) {
      summary->distances[uk] = Fusion::kInvalid;
      continue;
    }
    const auto slot = static_cast<std::size_t>(s.distance_count++);
    s.distance_row[slot] = row;
    s.distance_index[slot] = k;
    s.p_WN[slot] = c.p_WN;
    s.target(row) = c.distance_mm;
    s.variance(row) = c.sigma_mm * c.sigma_mm;
    row += 1;
  }
  s.rows = row;
  s.H.conservativeResize(s.linear_rows, 3);
  s.offset.conservativeResize(s.linear_rows);
  s.target.conservativeResize(row);
  s.variance.conservativeResize(row);
}

bool ComputeInnovationMoments(const StackedMeasurement& s, const StateVector& x,
                              const StateCovariance& P, const UnscentedWeights& weights,
                              InnovationMoments* moments) {
  const int rows = s.rows;
  const int nl = s.linear_rows;
  const int nd = s.distance_count;
  InnovationMoments& mo = *moments;
  mo.nu.resize(rows);
  mo.S.resize(rows, rows);
  mo.Pxz.resize(kStateSize, rows);
  const Eigen::Vector3d p = x.segment<3>(0);

  // Linear rows, closed form.
  // (lazyProduct: coefficient-wise products; Eigen's general kernels cost more than the flops
  // at these sizes.)
  if (nl > 0) {
    mo.nu.head(nl) = s.target.head(nl) - (s.H.lazyProduct(p) - s.offset);
    mo.Pxz.leftCols(nl) = P.leftCols<3>().lazyProduct(s.H.transpose());
    mo.S.topLeftCorner(nl, nl) = s.H.lazyProduct(mo.Pxz.topLeftCorner(3, nl));
  }
  if (nd > 0) {
    // The p parts of the sigma-point offsets: gamma L_pp (columns 0..2 of gamma L).
    Eigen::Matrix3d L_pp;
    if (!CholeskyLower<3>(P.topLeftCorner<3, 3>(), &L_pp)) return false;
    const Eigen::Matrix3d offsets = weights.gamma * L_pp;
    // Distances at the centre and at p +- offsets; the 12 points that do not move p give the
    // centre value.
    Eigen::Matrix<double, kMaxDistanceConstraints, 1> z0;
    Eigen::Matrix<double, kMaxDistanceConstraints, 3> z_plus;
    Eigen::Matrix<double, kMaxDistanceConstraints, 3> z_minus;
    for (int k = 0; k < nd; ++k) {
      const Eigen::Vector3d& n = s.p_WN[static_cast<std::size_t>(k)];
      z0(k) = (p - n).norm();
      for (int i = 0; i < 3; ++i) {
        z_plus(k, i) = (p + offsets.col(i) - n).norm();
        z_minus(k, i) = (p - offsets.col(i) - n).norm();
      }
    }
    const double w = weights.other;
    for (int k = 0; k < nd; ++k) {
      const double mean =
          z0(k) + w * ((z_plus.row(k).sum() - 3.0 * z0(k)) + (z_minus.row(k).sum() - 3.0 * z0(k)));
      const int r = nl + k;
      mo.nu(r) = s.target(r) - mean;
      // Deviations from the mean, stored in place.
      z0(k) -= mean;
      z_plus.row(k).array() -= mean;
      z_minus.row(k).array() -= mean;
    }
    for (int a = 0; a < nd; ++a) {
      for (int b = 0; b <= a; ++b) {
        const double s_ab =
            weights.cov0 * z0(a) * z0(b) +
            w * (z_plus.row(a).dot(z_plus.row(b)) + z_minus.row(a).dot(z_minus.row(b)) +
                 2.0 * (kStateSize - 3) * z0(a) * z0(b));
        mo.S(nl + a, nl + b) = s_ab;
        mo.S(nl + b, nl + a) = s_ab;
      }
    }
    // P_xz = w gamma L (Z+ - Z-)^T, of which only L's first three columns, P_xp L_pp^-T, count.
    Eigen::Matrix<double, 3, kStateSize> L_cols_t = P.topRows<3>();  // becomes L_pp^-1 P_px
    for (int c = 0; c < kStateSize; ++c) {
      L_cols_t(0, c) /= L_pp(0, 0);
      L_cols_t(1, c) = (L_cols_t(1, c) - L_pp(1, 0) * L_cols_t(0, c)) / L_pp(1, 1);
      L_cols_t(2, c) =
          (L_cols_t(2, c) - L_pp(2, 0) * L_cols_t(0, c) - L_pp(2, 1) * L_cols_t(1, c)) / L_pp(2, 2);
    }
    const Eigen::Matrix<double, kMaxDistanceConstraints, 3> z_diff =
        (w * weights.gamma) * (z_plus - z_minus);
    mo.Pxz.middleCols(nl, nd) = L_cols_t.transpose().lazyProduct(z_diff.topRows(nd).transpose());
    if (nl > 0) {
      // Cross terms between linear and distance rows: Cov(H p, d) = H P_pd.
      mo.S.block(0, nl, nl, nd) = s.H.lazyProduct(mo.Pxz.block(0, nl, 3, nd));
      mo.S.block(nl, 0, nd, nl) = mo.S.block(0, nl, nl, nd).transpose();
    }
  }
  mo.S.diagonal() += s.variance;
  return true;
}

double PartNis(const InnovationMoments& moments, int row, int n) {
  const auto& S = moments.S;
  const auto& nu = moments.nu;
  switch (n) {
    case 1:
      return S(row, row) > 0.0 ? nu(row) * nu(row) / S(row, row) : -1.0;
    case 2: {
      const double a = S(row, row);
      const double b = S(row, row + 1);
      const double d = S(row + 1, row + 1);
      const double det = a * d - b * b;
      if (!(a > 0.0 && det > 0.0)) return -1.0;
      const double x = nu(row);
      const double y = nu(row + 1);
      return (d * x * x - 2.0 * b * x * y + a * y * y) / det;
    }
    case 3: {
      Eigen::Matrix3d L;
      if (!CholeskyLower<3>(S.block<3, 3>(row, row), &L)) return -1.0;
      Eigen::Vector3d y = nu.segment<3>(row);  // L^-1 nu; the NIS is its squared norm
      y(0) /= L(0, 0);
      y(1) = (y(1) - L(1, 0) * y(0)) / L(1, 1);
      y(2) = (y(2) - L(2, 0) * y(0) - L(2, 1) * y(1)) / L(2, 2);
      return y.squaredNorm();
    }
    default:
      assert(false && "parts have 1 to 3 rows");
      return -1.0;
  }
}

}  // namespace skel::predict::internal
