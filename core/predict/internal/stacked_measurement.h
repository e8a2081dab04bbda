// The stacked measurement of one update and its predicted moments (DESIGN section 3.1).
//
// A Measurement becomes up to kMaxMeasurementRows rows, in this order: position (3), ray (2),
// distances (1 each). Position and ray rows are linear in the position p, z_r = h_r . p - c_r;
// distance rows are |p - p_WN|. Every row depends on p alone, which the moments exploit:
//   - for the linear rows the unscented transform is exact, so they are computed in closed
//     form: predicted z = H p, S = H P_pp H^T + R, P_xz = P_xp H^T;
//   - for the distance rows only the sigma points that move p differ from the centre. With
//     the state ordered (p, v, w), the first three columns of the lower Cholesky factor of P
//     are the only ones with a p part, and they are P_xp L_pp^-T (L_pp the factor of P_pp), so
//     the full nine-dimensional unscented transform needs a 3x3 factorisation and seven
//     evaluations of the distances, with exactly the same result.
#pragma once

#include <Eigen/Core>
#include <array>

#include "core/predict/internal/unscented.h"
#include "core/predict/marker_filter.h"

namespace skel::predict::internal {

using MeasVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxMeasurementRows, 1>;
using MeasMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxMeasurementRows,
                                 kMaxMeasurementRows>;
using CrossCovariance =
    Eigen::Matrix<double, kStateSize, Eigen::Dynamic, 0, kStateSize, kMaxMeasurementRows>;

struct StackedMeasurement {
  int rows = 0;
  int linear_rows = 0;  // rows [0, linear_rows) are linear, the rest are distances
  int position_row = -1;
  int ray_row = -1;
  int distance_count = 0;
  std::array<int, kMaxDistanceConstraints> distance_row{};
  std::array<int, kMaxDistanceConstraints> distance_index{};  // into Measurement::distances
  std::array<Eigen::Vector3d, kMaxDistanceConstraints> p_WN{};
  Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxMeasurementRows, 3> H;  // linear rows, on p
  MeasVector offset;                                                      // c_r of the linear rows
  MeasVector target;                                                      // z of every row
  MeasVector variance;                                                    // the diagonal of R
};

// The valid parts of `m` as rows; parts with non-finite values, a non-positive sigma, a
// negative distance or a zero ray direction are left out and marked kInvalid in `summary`.
void BuildStackedMeasurement(const Measurement& m, StackedMeasurement* stacked,
                             UpdateSummary* summary);

struct InnovationMoments {
  MeasVector nu;        // z - predicted z
  MeasMatrix S;         // innovation covariance, R included
  CrossCovariance Pxz;  // state-measurement cross-covariance
};

// The moments of `stacked` under the prediction (x, P). Returns false when the distance rows
// need the factor of P_pp and it does not exist (P is broken).
bool ComputeInnovationMoments(const StackedMeasurement& stacked, const StateVector& x,
                              const StateCovariance& P, const UnscentedWeights& weights,
                              InnovationMoments* moments);

// nu_part^T S_part^-1 nu_part over the n rows (1..3) from `row`; negative when that block of S
// is not positive definite.
double PartNis(const InnovationMoments& moments, int row, int n);

}  // namespace skel::predict::internal
