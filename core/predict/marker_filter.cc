// The marker filter (see marker_filter.h). The per-frame path is Predict, then Update: the
// general stacked update, or UpdatePositionOnly for the common measurement that is only a
// position; both end in FinishUpdate (turn-rate projection, sanity check, clocks).
//
// Noise defaults, and why (tune them on the recordings that matter; numbers below are from
// four 120 Hz recordings in ../shared/data/mocap: CMU 85_12 and 85_02, HDM05 bd and mm, with
// 0.5 mm noise added, 1 s measured then a 0.1 or 0.25 s artificial gap, every marker):
//
// - acceleration_psd q_a = 1e7 mm^2/s^3. White acceleration changes the velocity by
//   sqrt(q_a t) per axis in time t: 1 m/s in 0.1 s, 290 mm/s in one 120 Hz frame. Markers in
//   these recordings reach 12 m/s and 50 to 275 m/s^2 (feet and hands in 85_02). The gate
//   says what is too small: at gate_probability 0.9999 a consistent filter rejects 0.01 % of
//   clean measurements; on these recordings q_a = 1e5 rejects 3.7 %, 1e6 0.7 %, 3e6 0.2 %,
//   1e7 0.02 to 0.03 %, 3e7 under 0.01 %. Gap errors are flat (within 2 %) from 3e6 to 3e7
//   and grow beyond (1e8: +6 %), so 1e7 is the smallest value whose gating is near nominal.
//   With these defaults the 0.25 s gap RMSE is 120 mm, against 163 mm for a constant-velocity
//   filter and 162 mm for holding the last value (0.1 s: 32, 42 and 77 mm).
// - turn_rate_psd q_w = 64 rad^2/s^3. A limb marker's turn rate follows its segment's angular
//   velocity, which reverses within a fraction of a second (an arm swinging +-3 rad/s at 1 Hz
//   changes w by about 2.5 rad/s in 0.1 s; sqrt(64 x 0.1) = 2.5). On the recordings the gap
//   error falls as q_w grows to about 256 and rises again beyond 1024; 64 is within 1 to 7 %
//   of 256 on each file while keeping w meaningful on smooth paths (on a 1 mm-noise circle the
//   turn rate's steady sigma is about 5 rad/s at 64 and 9 rad/s at 256). q_w = 0 (a constant
//   turn) is 20 to 33 % worse.
// - initial_velocity_sigma 2 m/s, initial_turn_rate_sigma 5 rad/s: typical marker speeds and
//   limb angular rates; the two-point initialisation makes the velocity prior nearly
//   irrelevant (it pulls the difference quotient by under 1 %).
// - gate_probability 0.9999: one false rejection in 10^4 clean frames when the filter is
//   consistent, while a 100 mm spike (hundreds of sigma at 120 Hz) is always caught.
#include "core/predict/marker_filter.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/predict/internal/chi_square.h"
#include "core/predict/internal/small_cholesky.h"
#include "core/predict/internal/stacked_measurement.h"
#include "core/predict/internal/unscented.h"
#include "core/predict/internal/vtm_model.h"

namespace skel::predict {
namespace {

bool IsPositiveFinite(double value) { return std::isfinite(value) && value > 0.0; }

// P -= A B^T for 9 x r matrices A and B whose product is symmetric in exact arithmetic
// (A B^T = P_xz S^-1 P_xz^T): the lower triangle is computed and mirrored, so P stays exactly
// symmetric.
template <typename A, typename B>
void SubtractSymmetricProduct(const A& a, const B& b, StateCovariance* P) {
  const int r = static_cast<int>(a.cols());
  for (int j = 0; j < kStateSize; ++j) {
    for (int i = j; i < kStateSize; ++i) {
      double sum = 0.0;
      for (int k = 0; k < r; ++k) sum += a(i, k) * b(j, k);
      (*P)(i, j) -= sum;
      (*P)(j, i) = (*P)(i, j);
    }
  }
}

// x += K nu and P -= K S K^T = P_xz K^T with K = P_xz S^-1, for any number of rows. False
// (nothing changed) when S does not factor.
bool Fuse(const internal::MeasMatrix& S, const internal::MeasVector& nu,
          const internal::CrossCovariance& Pxz, StateVector* x, StateCovariance* P) {
  const int rows = static_cast<int>(S.rows());
  internal::MeasMatrix L = S;
  if (!internal::CholeskyLowerInPlace(&L, rows)) return false;
  using GainT =
      Eigen::Matrix<double, Eigen::Dynamic, kStateSize, 0, kMaxMeasurementRows, kStateSize>;
  GainT gain_t = Pxz.transpose();  // becomes K^T = S^-1 P_xz^T
  internal::CholeskySolveInPlace(L, rows, &gain_t);
  x->noalias() += gain_t.transpose().lazyProduct(nu);
  SubtractSymmetricProduct(Pxz, gain_t.transpose(), P);
  return true;
}

std::string Describe(const char* field, double value, const char* rule) {
  std::ostringstream out;
  out << field << " = " << value << ": " << rule;
  return out.str();
}

// P with its blocks reordered from (p, v, w) to (w, v, p).
StateCovariance ToTurnVelocityPosition(const StateCovariance& P) {
  StateCovariance out;
  constexpr int kFrom[3] = {6, 3, 0};  // where w, v, p start in P
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) out.block<3, 3>(3 * a, 3 * b) = P.block<3, 3>(kFrom[a], kFrom[b]);
  }
  return out;
}

}  // namespace

const char* ToString(Fusion fusion) {
  switch (fusion) {
    case Fusion::kAbsent:
      return "absent";
    case Fusion::kFused:
      return "fused";
    case Fusion::kGated:
      return "gated";
    case Fusion::kInvalid:
      return "invalid";
  }
  return "unknown";
}

bool MarkerFilter::Options::IsValid(std::string* why) const {
  struct Rule {
    const char* field;
    double value;
    bool ok;
    const char* rule;
  };
  const Rule rules[] = {
      {"acceleration_psd", acceleration_psd, IsPositiveFinite(acceleration_psd),
       "must be a positive finite number (mm^2/s^3)"},
      {"turn_rate_psd", turn_rate_psd, std::isfinite(turn_rate_psd) && turn_rate_psd >= 0.0,
       "must be a finite number >= 0 (rad^2/s^3)"},
      {"alpha", alpha, alpha >= 0.3 && alpha <= 1.0, "must be in [0.3, 1]"},
      {"beta", beta, std::isfinite(beta) && beta >= 0.0, "must be a finite number >= 0"},
      {"kappa", kappa, std::isfinite(kappa) && kappa > -kStateSize,
       "must be a finite number > -9 (the state size)"},
      {"initial_velocity_sigma", initial_velocity_sigma, IsPositiveFinite(initial_velocity_sigma),
       "must be a positive finite number (mm/s)"},
      {"initial_turn_rate_sigma", initial_turn_rate_sigma,
       IsPositiveFinite(initial_turn_rate_sigma), "must be a positive finite number (rad/s)"},
      {"reset_position_sigma", reset_position_sigma, IsPositiveFinite(reset_position_sigma),
       "must be a positive finite number (mm)"},
      {"gate_probability", gate_probability, gate_probability > 0.0 && gate_probability < 1.0,
       "must be in (0, 1)"},
      {"min_projection_speed", min_projection_speed,
       std::isfinite(min_projection_speed) && min_projection_speed >= 0.0,
       "must be a finite number >= 0 (mm/s)"},
      {"projected_turn_rate_sigma", projected_turn_rate_sigma,
       IsPositiveFinite(projected_turn_rate_sigma), "must be a positive finite number (rad/s)"},
      {"max_turn_rate_sigma", max_turn_rate_sigma, IsPositiveFinite(max_turn_rate_sigma),
       "must be a positive finite number (rad/s)"},
      {"reinitialize_after_gated_s", reinitialize_after_gated_s,
       std::isfinite(reinitialize_after_gated_s) && reinitialize_after_gated_s >= 0.0,
       "must be a finite number >= 0 (s; 0 disables re-initialisation)"},
      {"lost_after_s", lost_after_s, std::isfinite(lost_after_s) && lost_after_s >= 0.0,
       "must be a finite number >= 0 (s)"},
  };
  for (const Rule& r : rules) {
    if (!r.ok) {
      if (why != nullptr) *why = Describe(r.field, r.value, r.rule);
      return false;
    }
  }
  return true;
}

MarkerFilter::MarkerFilter() : MarkerFilter(Options()) {}

MarkerFilter::MarkerFilter(const Options& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) {
    throw std::invalid_argument("MarkerFilter::Options: " + why);
  }
  const internal::UnscentedWeights w =
      internal::ComputeUnscentedWeights(kStateSize, options_.alpha, options_.beta, options_.kappa);
  gamma_ = w.gamma;
  weight_m0_ = w.mean0;
  weight_c0_ = w.cov0;
  weight_i_ = w.other;
  for (int rows = 1; rows <= kMaxMeasurementRows; ++rows) {
    gate_thresholds_[static_cast<std::size_t>(rows)] =
        internal::ChiSquareQuantile(options_.gate_probability, rows);
  }
}

bool MarkerFilter::Initialize(const Eigen::Vector3d& p_WM, double position_sigma_mm) {
  if (!p_WM.allFinite() || !IsPositiveFinite(position_sigma_mm)) return false;
  x_.setZero();
  x_.segment<3>(0) = p_WM;
  StateVector variances;
  variances << Eigen::Vector3d::Constant(position_sigma_mm * position_sigma_mm),
      Eigen::Vector3d::Constant(options_.initial_velocity_sigma * options_.initial_velocity_sigma),
      Eigen::Vector3d::Constant(options_.initial_turn_rate_sigma *
                                options_.initial_turn_rate_sigma);
  P_ = variances.asDiagonal();
  last_good_p_ = p_WM;
  time_since_fused_s_ = 0.0;
  time_since_position_s_ = 0.0;
  in_gated_run_ = false;
  initialized_ = true;
  return true;
}

bool MarkerFilter::Initialize(const Eigen::Vector3d& p_first, const Eigen::Vector3d& p_second,
                              double dt_s, double position_sigma_mm) {
  if (!p_second.allFinite() || !IsPositiveFinite(dt_s)) return false;
  if (!Initialize(p_first, position_sigma_mm)) return false;
  Predict(dt_s);
  Measurement m;
  m.SetPosition(p_second, position_sigma_mm);
  UpdateImpl(m, /*gate=*/false);
  return true;
}

void MarkerFilter::Clear() {
  initialized_ = false;
  in_gated_run_ = false;
  x_.setZero();
  P_.setIdentity();
  time_since_fused_s_ = 0.0;
  time_since_position_s_ = 0.0;
}

void MarkerFilter::SetState(const StateVector& x, const StateCovariance& P) {
  x_ = x;
  P_ = P;
  if (x.segment<3>(0).allFinite()) last_good_p_ = x.segment<3>(0);
  initialized_ = true;
}

// The state and the variances are finite. A sum is finite only if every term is (NaN and
// infinities propagate; a sum of finite terms that overflows is just as broken). A non-finite
// covariance off the diagonal is caught by the next factorisation, which sees it in a pivot.
bool MarkerFilter::StateIsSane() const { return std::isfinite(x_.sum() + P_.diagonal().sum()); }

// Cholesky factor of P (internal/small_cholesky.h rather than Eigen::LLT, which costs several
// times more at this size); when P is not numerically positive definite, retries with a jitter
// of 1e-10, 1e-8, 1e-6 and 1e-4 times its diagonal (scale-free, so position and velocity
// variances, which differ by many orders of magnitude, are treated alike).
bool MarkerFilter::FactorCovariance(const StateCovariance& P, StateCovariance* L,
                                    bool* jittered) const {
  if (internal::CholeskyLower(P, L)) return true;
  const StateVector scale = P.diagonal().cwiseAbs().cwiseMax(1e-300);
  double epsilon = 1e-10;
  for (int attempt = 0; attempt < 4; ++attempt, epsilon *= 100.0) {
    StateCovariance jittered_P = P;
    jittered_P.diagonal() += epsilon * scale;
    if (internal::CholeskyLower(jittered_P, L)) {
      *jittered = true;
      return true;
    }
  }
  return false;
}

void MarkerFilter::ResetAroundLastGoodPosition() {
  const Eigen::Vector3d p = last_good_p_.allFinite() ? last_good_p_ : Eigen::Vector3d::Zero();
  const double fused = time_since_fused_s_;
  const double position = time_since_position_s_;
  Initialize(p, options_.reset_position_sigma);
  // A reset brings no information: keep the clocks running.
  time_since_fused_s_ = fused;
  time_since_position_s_ = position;
  ++reset_count_;
}

PredictSummary MarkerFilter::Predict(double dt_s) {
  PredictSummary summary;
  if (!initialized_ || !IsPositiveFinite(dt_s)) return summary;
  summary.predicted = true;

  // The sigma points are x and x +- gamma L_j, L a square root of P. Taking L as the lower
  // Cholesky factor of P with the state ordered (w, v, p), its first three columns move w, v
  // and p, the next three only v and p, the last three only p (any square root of P gives a
  // valid unscented transform). The VTM is linear in (p, v) for fixed w, so the 12 points on
  // the v and p columns map exactly to Y0 +- e_j with e_j the linear image of the offset; only
  // the 6 points on the w columns need the nonlinear model. The moments below are the scaled
  // unscented mean and covariance of all 19 points, grouped accordingly.
  StateCovariance L;  // rows and columns in (w, v, p) order
  if (!StateIsSane() || !FactorCovariance(ToTurnVelocityPosition(P_), &L, &summary.jittered)) {
    ResetAroundLastGoodPosition();
    summary.reset = true;
    L = ToTurnVelocityPosition(P_).diagonal().cwiseSqrt().asDiagonal();  // reset P is diagonal
  }
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  const Eigen::Vector3d p = x_.segment<3>(0);
  const Eigen::Vector3d v = x_.segment<3>(3);
  const Eigen::Vector3d w = x_.segment<3>(6);
  const StateCovariance G = gamma_ * L;  // sigma-point offsets, rows and columns (w, v, p)

  // The centre, and the (p, v) images e_j of the v and p columns (j = 3..8).
  const internal::VtmCoefficients c0 = internal::ComputeVtmCoefficients(w.squaredNorm(), dt_s);
  Eigen::Vector3d dp;
  Eigen::Vector3d v_new;
  internal::ApplyVtm(c0, dt_s, v, w, &dp, &v_new);
  Vector6d y0;
  y0.head<3>() = p + dp;
  y0.tail<3>() = v_new;
  Eigen::Matrix<double, 6, 6> E;
  for (int j = 3; j < kStateSize; ++j) {
    const Eigen::Vector3d d_v = G.block<3, 1>(3, j);
    const Eigen::Vector3d d_p = G.block<3, 1>(6, j);
    internal::ApplyVtm(c0, dt_s, d_v, w, &dp, &v_new);  // linear in the velocity
    E.block<3, 1>(0, j - 3) = d_p + dp;
    E.block<3, 1>(3, j - 3) = v_new;
  }
  // The 6 points on the w columns, through the full model: columns 0..2 are +, 3..5 are -.
  Eigen::Matrix<double, 6, 6> Yw;
  for (int j = 0; j < 3; ++j) {
    for (const double sign : {1.0, -1.0}) {
      const Eigen::Vector3d w_j = w + sign * G.block<3, 1>(0, j);
      const internal::VtmCoefficients c = internal::ComputeVtmCoefficients(w_j.squaredNorm(), dt_s);
      internal::ApplyVtm(c, dt_s, v + sign * G.block<3, 1>(3, j), w_j, &dp, &v_new);
      const int column = sign > 0.0 ? j : 3 + j;
      Yw.block<3, 1>(0, column) = p + sign * G.block<3, 1>(6, j) + dp;
      Yw.block<3, 1>(3, column) = v_new;
    }
  }
  // Mean: the weights sum to 1 and the +- pairs Y0 +- e_j cancel; w is unchanged, so its mean
  // is w.
  const Vector6d mean = y0 + weight_i_ * (Yw.colwise() - y0).rowwise().sum();
  const Vector6d d0 = y0 - mean;
  const Eigen::Matrix<double, 6, 6> Dw = Yw.colwise() - mean;
  // (p, v) block: centre, the 6 w points, and sum over the 12 points (d0 +- e_j)(d0 +- e_j)^T =
  // 12 d0 d0^T + 2 E E^T. Lower triangle, mirrored: P stays exactly symmetric.
  StateCovariance P;
  const double weight_d0 = weight_c0_ + 2.0 * (kStateSize - 3) * weight_i_;
  for (int j = 0; j < 6; ++j) {
    for (int i = j; i < 6; ++i) {
      double sum_w = 0.0;
      double sum_e = 0.0;
      for (int k = 0; k < 6; ++k) {
        sum_w += Dw(i, k) * Dw(j, k);
        sum_e += E(i, k) * E(j, k);
      }
      P(i, j) = weight_i_ * (sum_w + 2.0 * sum_e) + weight_d0 * d0(i) * d0(j);
      P(j, i) = P(i, j);
    }
  }
  // w deviates by exactly +-gamma L_w on the w columns and 0 elsewhere: P_ww is unchanged and
  // the cross-covariance is w_i sum_j (Y+_j - Y-_j) (gamma L_w,j)^T.
  P.topRightCorner<6, 3>() =
      weight_i_ *
      (Yw.leftCols<3>() - Yw.rightCols<3>()).lazyProduct(G.topLeftCorner<3, 3>().transpose());
  P.bottomLeftCorner<3, 6>() = P.topRightCorner<6, 3>().transpose();
  P.bottomRightCorner<3, 3>() = P_.bottomRightCorner<3, 3>();
  StateVector mean_x;
  mean_x.head<6>() = mean;
  mean_x.tail<3>() = w;

  // Process noise. White-noise acceleration of density q_a on each axis of (p, v):
  // [[q T^3/3, q T^2/2], [q T^2/2, q T]]; random walk of density q_w on w: q_w T.
  const double q = options_.acceleration_psd;
  const double t2 = dt_s * dt_s;
  const double q_pp = q * t2 * dt_s / 3.0;
  const double q_pv = q * t2 / 2.0;
  const double q_vv = q * dt_s;
  const double max_w_variance = options_.max_turn_rate_sigma * options_.max_turn_rate_sigma;
  const double q_ww =
      P.block<3, 3>(6, 6).trace() / 3.0 < max_w_variance ? options_.turn_rate_psd * dt_s : 0.0;
  for (int a = 0; a < 3; ++a) {
    P(a, a) += q_pp;
    P(a, 3 + a) += q_pv;
    P(3 + a, a) += q_pv;
    P(3 + a, 3 + a) += q_vv;
    P(6 + a, 6 + a) += q_ww;
  }

  x_ = mean_x;
  P_ = P;
  time_since_fused_s_ += dt_s;
  time_since_position_s_ += dt_s;
  if (in_gated_run_) {
    gated_run_s_ += dt_s;
    since_last_gated_s_ += dt_s;
  }
  if (!StateIsSane()) {
    ResetAroundLastGoodPosition();
    summary.reset = true;
    return summary;
  }
  last_good_p_ = x_.segment<3>(0);
  return summary;
}

UpdateSummary MarkerFilter::Update(const Measurement& measurement) {
  return UpdateImpl(measurement, options_.gate);
}

UpdateSummary MarkerFilter::UpdateImpl(const Measurement& m, bool gate) {
  UpdateSummary summary;
  for (int k = 0; k < std::clamp(m.distance_count, 0, kMaxDistanceConstraints); ++k) {
    summary.distances[static_cast<std::size_t>(k)] = Fusion::kFused;  // refined below
  }
  if (m.has_position) summary.position = Fusion::kFused;
  if (m.has_ray) summary.ray = Fusion::kFused;

  if (!initialized_) {
    summary.distances.fill(Fusion::kAbsent);
    summary.ray = Fusion::kAbsent;
    if (m.has_position) {
      if (Initialize(m.p_WM, m.position_sigma_mm)) {
        summary.initialized = true;
        summary.rows_fused = 3;
      } else {
        summary.position = Fusion::kInvalid;
      }
    }
    return summary;
  }

  if (m.has_position && m.distance_count == 0 && !m.has_ray) {
    UpdatePositionOnly(m, gate, &summary);
    return summary;
  }

  internal::StackedMeasurement stacked;
  internal::BuildStackedMeasurement(m, &stacked, &summary);
  if (stacked.rows == 0) return summary;

  internal::InnovationMoments moments;
  if (!StateIsSane() ||
      !internal::ComputeInnovationMoments(stacked, x_, P_,
                                          {gamma_, weight_m0_, weight_c0_, weight_i_}, &moments)) {
    ResetAroundLastGoodPosition();
    summary = UpdateSummary();
    summary.reset = true;
    return summary;
  }

  // Gate each part on its own (see Options::gate) and collect the rows that pass.
  std::array<int, kMaxMeasurementRows> accepted{};
  int accepted_count = 0;
  auto test_part = [&](int row, int n, Fusion* fusion, double* nis) {
    *nis = internal::PartNis(moments, row, n);
    if (*nis < 0.0) {
      *fusion = Fusion::kInvalid;
      *nis = 0.0;
    } else if (gate && *nis > gate_thresholds_[static_cast<std::size_t>(n)]) {
      *fusion = Fusion::kGated;
    } else {
      for (int r = 0; r < n; ++r) accepted[static_cast<std::size_t>(accepted_count++)] = row + r;
    }
  };
  if (stacked.position_row >= 0) {
    test_part(stacked.position_row, 3, &summary.position, &summary.position_nis);
  }
  if (stacked.ray_row >= 0) test_part(stacked.ray_row, 2, &summary.ray, &summary.ray_nis);
  for (int k = 0; k < stacked.distance_count; ++k) {
    const auto slot = static_cast<std::size_t>(k);
    const auto index = static_cast<std::size_t>(stacked.distance_index[slot]);
    test_part(stacked.distance_row[slot], 1, &summary.distances[index],
              &summary.distance_nis[index]);
  }
  if (summary.position == Fusion::kGated) {
    if (HandleGatedPosition(m, &summary)) return summary;
  } else if (summary.position == Fusion::kFused) {
    in_gated_run_ = false;
  }
  if (accepted_count == 0) return summary;

  bool fused = false;
  if (accepted_count == stacked.rows) {
    fused = Fuse(moments.S, moments.nu, moments.Pxz, &x_, &P_);
  } else {
    // The accepted rows, compacted.
    internal::MeasMatrix S_a(accepted_count, accepted_count);
    internal::MeasVector nu_a(accepted_count);
    internal::CrossCovariance Pxz_a(kStateSize, accepted_count);
    for (int i = 0; i < accepted_count; ++i) {
      const int ri = accepted[static_cast<std::size_t>(i)];
      nu_a(i) = moments.nu(ri);
      Pxz_a.col(i) = moments.Pxz.col(ri);
      for (int j = 0; j < accepted_count; ++j) {
        S_a(i, j) = moments.S(ri, accepted[static_cast<std::size_t>(j)]);
      }
    }
    fused = Fuse(S_a, nu_a, Pxz_a, &x_, &P_);
  }
  if (!fused) {
    // The parts passed on their own but do not factor jointly (the unscented S of the
    // distances can be indefinite when alpha < 1); use none of them rather than a broken gain.
    for (int i = 0; i < accepted_count; ++i) {
      const int ri = accepted[static_cast<std::size_t>(i)];
      if (ri == stacked.position_row) summary.position = Fusion::kInvalid;
      if (ri == stacked.ray_row) summary.ray = Fusion::kInvalid;
      for (int k = 0; k < stacked.distance_count; ++k) {
        const auto slot = static_cast<std::size_t>(k);
        if (ri == stacked.distance_row[slot]) {
          summary.distances[static_cast<std::size_t>(stacked.distance_index[slot])] =
              Fusion::kInvalid;
        }
      }
    }
    return summary;
  }
  FinishUpdate(accepted_count, &summary);
  return summary;
}

// The same update as the general path for a measurement that is only a position (most of
// them), in fixed-size algebra: z = p, so S = P_pp + R and P_xz = P_xp.
void MarkerFilter::UpdatePositionOnly(const Measurement& m, bool gate, UpdateSummary* summary) {
  summary->position = Fusion::kFused;
  if (!m.p_WM.allFinite() || !IsPositiveFinite(m.position_sigma_mm)) {
    summary->position = Fusion::kInvalid;
    return;
  }
  if (!StateIsSane()) {
    ResetAroundLastGoodPosition();
    *summary = UpdateSummary();
    summary->reset = true;
    return;
  }
  Eigen::Matrix3d S = P_.topLeftCorner<3, 3>();
  S.diagonal().array() += m.position_sigma_mm * m.position_sigma_mm;
  Eigen::Matrix3d L;
  if (!internal::CholeskyLower(S, &L)) {  // P_pp + R not positive definite: P is broken
    ResetAroundLastGoodPosition();
    *summary = UpdateSummary();
    summary->reset = true;
    return;
  }
  // S^-1 = L^-T L^-1, with the inverse of the lower-triangular L written out.
  Eigen::Matrix3d L_inv = Eigen::Matrix3d::Zero();
  L_inv(0, 0) = 1.0 / L(0, 0);
  L_inv(1, 1) = 1.0 / L(1, 1);
  L_inv(2, 2) = 1.0 / L(2, 2);
  L_inv(1, 0) = -L(1, 0) * L_inv(0, 0) * L_inv(1, 1);
  L_inv(2, 1) = -L(2, 1) * L_inv(1, 1) * L_inv(2, 2);
  L_inv(2, 0) = -(L(2, 0) * L_inv(0, 0) + L(2, 1) * L_inv(1, 0)) * L_inv(2, 2);
  const Eigen::Vector3d nu = m.p_WM - x_.segment<3>(0);
  const Eigen::Vector3d whitened = L_inv * nu;
  summary->position_nis = whitened.squaredNorm();
  if (gate && summary->position_nis > gate_thresholds_[3]) {
    summary->position = Fusion::kGated;
    HandleGatedPosition(m, summary);
    return;
  }
  in_gated_run_ = false;
  const Eigen::Matrix3d S_inv = L_inv.transpose() * L_inv;
  const Eigen::Matrix<double, kStateSize, 3> Pxz = P_.leftCols<3>();
  const Eigen::Matrix<double, kStateSize, 3> K = Pxz.lazyProduct(S_inv);
  x_.noalias() += K.lazyProduct(nu);
  SubtractSymmetricProduct(K, Pxz, &P_);
  FinishUpdate(3, summary);
}

// Common end of a fusing update: the turn-rate projection, the sanity check and the clocks.
void MarkerFilter::FinishUpdate(int rows_fused, UpdateSummary* summary) {
  ProjectTurnRate();
  if (!StateIsSane()) {
    ResetAroundLastGoodPosition();
    *summary = UpdateSummary();
    summary->reset = true;
    return;
  }
  summary->rows_fused = rows_fused;
  time_since_fused_s_ = 0.0;
  if (summary->position == Fusion::kFused) time_since_position_s_ = 0.0;
  last_good_p_ = x_.segment<3>(0);
}

// A run of gated positions that lasts reinitialize_after_gated_s means the filter has lost the
// marker (typically after a gap whose extrapolation went wrong: the first position back is
// fused with a badly wrong velocity correction, and every later one fails the gate). The last
// two gated positions agree with each other, so they re-initialise position and velocity.
bool MarkerFilter::HandleGatedPosition(const Measurement& m, UpdateSummary* summary) {
  if (in_gated_run_ && options_.reinitialize_after_gated_s > 0.0 &&
      gated_run_s_ >= options_.reinitialize_after_gated_s && since_last_gated_s_ > 0.0) {
    const Eigen::Vector3d p_first = last_gated_p_;
    const double dt = since_last_gated_s_;
    *summary = UpdateSummary();
    // Starts at p_first dt ago and predicts to now; the clocks end at 0 (a position was fused).
    Initialize(p_first, m.p_WM, dt, std::max(last_gated_sigma_, m.position_sigma_mm));
    summary->position = Fusion::kFused;
    summary->rows_fused = 3;
    summary->reinitialized = true;
    ++reinitialize_count_;
    return true;
  }
  if (!in_gated_run_) {
    in_gated_run_ = true;
    gated_run_s_ = 0.0;
  }
  since_last_gated_s_ = 0.0;
  last_gated_p_ = m.p_WM;
  last_gated_sigma_ = m.position_sigma_mm;
  return false;
}

// Removes w's component along v: w <- Pi w with Pi = I - u u^T, u = v / |v|, and
// P <- J P J^T with J = diag(I, I, Pi), plus projected_turn_rate_sigma^2 u u^T so that P stays
// positive definite. J ignores how Pi itself depends on v; that term is of the order
// |w| sigma_v / |v|, small once the marker moves faster than its velocity uncertainty.
void MarkerFilter::ProjectTurnRate() {
  if (!options_.project_turn_rate) return;
  const Eigen::Vector3d v = x_.segment<3>(3);
  const double speed = v.norm();
  if (!(speed > options_.min_projection_speed)) return;
  const Eigen::Vector3d u = v / speed;
  x_.segment<3>(6) -= u.dot(x_.segment<3>(6)) * u;
  // In rank-one form: P_xw Pi = P_xw - (P_xw u) u^T and
  // Pi P_ww Pi = P_ww - a u^T - u a^T + (u^T a) u u^T with a = P_ww u.
  const Eigen::Matrix<double, 6, 1> b = P_.block<6, 3>(0, 6).lazyProduct(u);
  const Eigen::Vector3d a = P_.block<3, 3>(6, 6).lazyProduct(u);
  const double floor = options_.projected_turn_rate_sigma * options_.projected_turn_rate_sigma;
  const double c = u.dot(a) + floor;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 6; ++i) {
      P_(i, 6 + j) -= b(i) * u(j);
      P_(6 + j, i) = P_(i, 6 + j);
    }
    for (int i = j; i < 3; ++i) {
      P_(6 + i, 6 + j) += -a(i) * u(j) - u(i) * a(j) + c * u(i) * u(j);
      P_(6 + j, 6 + i) = P_(6 + i, 6 + j);
    }
  }
}

}  // namespace skel::predict
