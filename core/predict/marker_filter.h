// Marker prediction: one unscented Kalman filter per marker with the variable-turn model
// (DESIGN section 3.1; Aristidou & Lasenby 2013, UCY-CS-TR-13-2).
//
// State x = (p, v, w), all in the world frame W: position p (mm), velocity v (mm/s) and turn-rate
// vector w (rad/s), with a 9x9 covariance P. Between frames the velocity turns about w and the
// position integrates it exactly (internal/vtm_model.h); w follows a random walk, which is what
// makes the turn "variable". Process noise is white-noise acceleration on (p, v) with spectral
// density Options::acceleration_psd and a random walk on w with density Options::turn_rate_psd.
//
// Each frame the caller runs Predict(dt) and then, when it has anything to say about the marker,
// one Update(measurement) that fuses in one stacked, gated, unscented update:
//   - a position (a measured marker, sigma about 1 mm; or a rigid-transfer prediction from the
//     marker's segment, with that segment's non-rigidity as sigma),
//   - up to kMaxDistanceConstraints distances |p - p_WN| = d to measured neighbours,
//   - a single-camera ray: p lies on origin + s * direction.
// With nothing to fuse, Predict alone is the pure prediction; time_since_fused_s() and lost()
// let the caller flag the marker as lost.
//
// After each update the component of w along v, which one frame's acceleration w x v cannot
// show, is removed from the mean and the covariance (Options::project_turn_rate).
//
// Real-time contract: Predict, Update and every accessor allocate nothing, take no locks, never
// throw and never log; all storage is fixed-size Eigen. Construction and Initialize may not be
// on the real-time path (construction computes the gate thresholds and may throw on bad options).
//
// Failure handling: missing or NaN inputs are data, never errors. A measurement part with a
// non-finite value, a non-positive sigma or a zero ray direction is skipped and reported as
// kInvalid. If the covariance stops being finite and positive definite (after a jitter
// fallback) the filter resets itself around its last good position with a large covariance,
// reports it in the summary and counts it in reset_count(). If measured positions keep
// failing the gate (the filter, not the data, is wrong) it re-initialises from them; see
// Options::reinitialize_after_gated_s.
//
// Gating is per part: the position, each distance and the ray are tested on their own, each
// against its own rows' chi-square quantile, and only the parts that pass are fused (together,
// in one update). A spike on the position thus leaves good constraints usable, and a bad
// neighbour does not throw away a good position.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace skel::predict {

inline constexpr int kStateSize = 9;
// Three: a marker on a joint keeps its distances to the markers of both segments it joins, so
// three neighbours across the two pin it to a point where two would leave a circle.
inline constexpr int kMaxDistanceConstraints = 3;
// Position (3) + distances (1 each) + ray (2).
inline constexpr int kMaxMeasurementRows = 3 + kMaxDistanceConstraints + 2;

// (p mm, v mm/s, w rad/s), world frame.
using StateVector = Eigen::Matrix<double, kStateSize, 1>;
using StateCovariance = Eigen::Matrix<double, kStateSize, kStateSize>;

// |p - p_WN| = distance_mm, with standard deviation sigma_mm (which should include the
// neighbour's own position uncertainty and the spread of the distance over time).
struct DistanceConstraint {
  Eigen::Vector3d p_WN = Eigen::Vector3d::Zero();  // the neighbour's position, mm
  double distance_mm = 0.0;
  double sigma_mm = 1.0;
};

// The marker lies on the line p_WO + s * u_W (s any real). sigma_mm is the standard deviation of
// the marker's distance from the line in each of the two perpendicular directions; it grows with
// the distance from the camera (angular error times range), which the caller knows.
struct RayConstraint {
  Eigen::Vector3d p_WO = Eigen::Vector3d::Zero();  // the camera's centre, mm
  Eigen::Vector3d u_W = Eigen::Vector3d::UnitZ();  // direction; normalised inside, must be nonzero
  double sigma_mm = 2.0;
};

// Everything known about one marker this frame; the caller fills the parts it has.
struct Measurement {
  bool has_position = false;
  Eigen::Vector3d p_WM = Eigen::Vector3d::Zero();  // measured or transferred position, mm
  double position_sigma_mm = 1.0;                  // per axis

  int distance_count = 0;  // 0..kMaxDistanceConstraints; the first ones of `distances` are used
  std::array<DistanceConstraint, kMaxDistanceConstraints> distances{};

  bool has_ray = false;
  RayConstraint ray{};

  void SetPosition(const Eigen::Vector3d& p, double sigma_mm) {
    has_position = true;
    p_WM = p;
    position_sigma_mm = sigma_mm;
  }
  // Returns false (and changes nothing) when kMaxDistanceConstraints are already set.
  bool AddDistance(const Eigen::Vector3d& p_neighbour, double distance_mm, double sigma_mm) {
    if (distance_count >= kMaxDistanceConstraints) return false;
    distances[static_cast<std::size_t>(distance_count++)] = {p_neighbour, distance_mm, sigma_mm};
    return true;
  }
  void SetRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double sigma_mm) {
    has_ray = true;
    ray = {origin, direction, sigma_mm};
  }
  [[nodiscard]] bool empty() const { return !has_position && distance_count == 0 && !has_ray; }
};

// What happened to one part of a measurement.
enum class Fusion : std::uint8_t {
  kAbsent,   // not given
  kFused,    // used in the update
  kGated,    // implausible (Mahalanobis distance above the gate), not used
  kInvalid,  // non-finite value, non-positive sigma or zero ray direction, not used
};
const char* ToString(Fusion fusion);

struct PredictSummary {
  bool predicted = false;  // false when uninitialised or dt_s is not a positive finite number
  bool jittered = false;   // the covariance needed diagonal jitter to factor
  bool reset = false;      // the filter reset itself (see reset_count())
};

struct UpdateSummary {
  Fusion position = Fusion::kAbsent;
  std::array<Fusion, kMaxDistanceConstraints> distances{};  // kAbsent beyond distance_count
  Fusion ray = Fusion::kAbsent;

  // Squared Mahalanobis distance (normalised innovation squared) of each given, valid part
  // against the prediction; compare with MarkerFilter::gate_threshold(rows). 0 when not
  // computed.
  double position_nis = 0.0;
  std::array<double, kMaxDistanceConstraints> distance_nis{};
  double ray_nis = 0.0;

  int rows_fused = 0;        // rows of the stacked measurement that were used
  bool initialized = false;  // this update initialised the filter from its position
  bool reset = false;        // the filter reset itself; nothing was fused
  // Positions had been gated for Options::reinitialize_after_gated_s: the filter re-initialised
  // from the previous and this gated position (position is then kFused, the rest unused).
  bool reinitialized = false;

  [[nodiscard]] bool fused() const { return rows_fused > 0; }
  [[nodiscard]] bool any_gated() const {
    bool gated = position == Fusion::kGated || ray == Fusion::kGated;
    for (Fusion d : distances) gated = gated || d == Fusion::kGated;
    return gated;
  }
};

class MarkerFilter {
 public:
  struct Options {
    // Process noise. acceleration_psd (q_a, mm^2/s^3) is the spectral density of the white
    // acceleration driving (p, v): over dt the velocity gains variance q_a dt per axis.
    // turn_rate_psd (q_w, rad^2/s^3) drives the random walk of w: variance q_w dt per axis.
    // The defaults were chosen on 120 Hz CMU and HDM05 recordings; the reasoning and the
    // numbers are at the top of marker_filter.cc.
    double acceleration_psd = 1.0e7;
    double turn_rate_psd = 64.0;

    // Scaled unscented transform (Julier 2002; van der Merwe 2004): alpha in [0.3, 1] spreads
    // the sigma points, beta = 2 is optimal for Gaussian priors, kappa > -9.
    double alpha = 0.5;
    double beta = 2.0;
    double kappa = 0.0;

    // Initial standard deviations (also used by a self-reset).
    double initial_velocity_sigma = 2000.0;  // mm/s; markers move up to about 12 m/s
    double initial_turn_rate_sigma = 5.0;    // rad/s
    double reset_position_sigma = 100.0;     // mm, around the last good position

    // Gating: each part of a measurement (the position; each distance; the ray) is tested on its
    // own against the chi-square quantile of gate_probability with that part's rows, so that a
    // spike on the position does not throw away good constraints, and vice versa.
    bool gate = true;
    double gate_probability = 0.9999;

    // Remove w's component along v after each update (DESIGN 3.1). It is invisible in one
    // frame's acceleration, but not over several frames: on a helix it is what turns the
    // acceleration, and removing it makes the model follow the osculating circle instead
    // (worse in long gaps; see TracksHelixAndPredictsThroughGap). On the 120 Hz recordings
    // used for the defaults removing it is slightly better (3 % lower gap error), so it is on.
    bool project_turn_rate = true;
    // ... but only when |v| is above this (mm/s): below it the direction of v is noise.
    double min_projection_speed = 10.0;
    // The standard deviation kept along v for w after the projection (rad/s), so that P stays
    // positive definite; the process model barely depends on it.
    double projected_turn_rate_sigma = 0.01;
    // The random walk on w stops adding variance once the mean standard deviation of w reaches
    // this (rad/s), so that w stays bounded while it is unobservable (a marker at rest).
    double max_turn_rate_sigma = 20.0;

    // Re-acquisition: when positions have been gated without a break for at least this long
    // (s), the filter is wrong rather than the data (a spike lasts a frame or two; a filter that
    // mispredicted after a gap, or a marker that really jumped, keeps failing the gate). It then
    // re-initialises from the last two gated positions. 0 disables this.
    double reinitialize_after_gated_s = 0.015;

    // lost() is true once no measurement part has been fused for longer than this (s).
    double lost_after_s = 0.5;

    // True when every field is usable; otherwise false with `why` (if not null) naming the
    // field, its value and the rule, e.g. "alpha = 0.1: must be in [0.3, 1]".
    bool IsValid(std::string* why) const;
  };

  MarkerFilter();
  // Throws std::invalid_argument with IsValid's message when the options are not valid.
  explicit MarkerFilter(const Options& options);

  // Starts at p_WM with zero velocity and turn rate: per-axis sigmas position_sigma_mm,
  // initial_velocity_sigma and initial_turn_rate_sigma. Returns false (and leaves the filter
  // unchanged) when p_WM or the sigma is not finite, or the sigma is not positive.
  bool Initialize(const Eigen::Vector3d& p_WM, double position_sigma_mm);
  // Starts from two positions dt_s apart (p_second is the current one): Initialize(p_first),
  // Predict(dt_s), then an ungated update with p_second, so the velocity is their difference
  // quotient with the matching covariance.
  bool Initialize(const Eigen::Vector3d& p_first, const Eigen::Vector3d& p_second, double dt_s,
                  double position_sigma_mm);
  // Forgets everything; the next Initialize (or Update with a position) starts again.
  void Clear();

  // Propagates the state by dt_s seconds. Does nothing when uninitialised or when dt_s is not a
  // positive finite number (summary.predicted = false).
  PredictSummary Predict(double dt_s);

  // Fuses the measurement's parts into the predicted state (see Measurement and Options::gate).
  // On an uninitialised filter, a valid position initialises it (summary.initialized) and the
  // other parts are ignored; without one nothing happens.
  UpdateSummary Update(const Measurement& measurement);

  [[nodiscard]] bool initialized() const { return initialized_; }
  [[nodiscard]] const StateVector& state() const { return x_; }
  [[nodiscard]] const StateCovariance& covariance() const { return P_; }
  [[nodiscard]] Eigen::Vector3d position() const { return x_.segment<3>(0); }
  [[nodiscard]] Eigen::Vector3d velocity() const { return x_.segment<3>(3); }
  [[nodiscard]] Eigen::Vector3d turn_rate() const { return x_.segment<3>(6); }

  // Seconds of Predict since any part of a measurement was last fused (or since initialisation),
  // and since a position was last fused.
  [[nodiscard]] double time_since_fused_s() const { return time_since_fused_s_; }
  [[nodiscard]] double time_since_position_s() const { return time_since_position_s_; }
  [[nodiscard]] bool lost() const { return time_since_fused_s_ > options_.lost_after_s; }

  // How often the filter has reset itself, and re-initialised after gated positions, since
  // construction (Clear keeps the counts).
  [[nodiscard]] int reset_count() const { return reset_count_; }
  [[nodiscard]] int reinitialize_count() const { return reinitialize_count_; }

  // The squared Mahalanobis distance above which a part with `rows` rows is gated (1..7).
  [[nodiscard]] double gate_threshold(int rows) const {
    return gate_thresholds_[static_cast<std::size_t>(rows)];
  }
  [[nodiscard]] const Options& options() const { return options_; }

  // Replaces the state and covariance as given (no checks: a non-finite or indefinite
  // covariance is caught by the next Predict at the latest, which resets). Marks the filter
  // initialised.
  void SetState(const StateVector& x, const StateCovariance& P);

 private:
  bool FactorCovariance(const StateCovariance& P, StateCovariance* L, bool* jittered) const;
  void ResetAroundLastGoodPosition();
  void ProjectTurnRate();
  UpdateSummary UpdateImpl(const Measurement& measurement, bool gate);
  void UpdatePositionOnly(const Measurement& measurement, bool gate, UpdateSummary* summary);
  void FinishUpdate(int rows_fused, UpdateSummary* summary);
  // Tracks runs of gated positions; true when the filter re-initialised.
  bool HandleGatedPosition(const Measurement& measurement, UpdateSummary* summary);
  [[nodiscard]] bool StateIsSane() const;

  Options options_;
  // Scaled-UT constants.
  double gamma_ = 0.0;      // sqrt(n + lambda): sigma points are x +- gamma * columns of L
  double weight_m0_ = 0.0;  // mean weight of the centre point
  double weight_c0_ = 0.0;  // covariance weight of the centre point
  double weight_i_ = 0.0;   // weight of each other point (mean and covariance)
  std::array<double, kMaxMeasurementRows + 1> gate_thresholds_{};

  bool initialized_ = false;
  StateVector x_ = StateVector::Zero();
  StateCovariance P_ = StateCovariance::Identity();
  Eigen::Vector3d last_good_p_ = Eigen::Vector3d::Zero();
  double time_since_fused_s_ = 0.0;
  double time_since_position_s_ = 0.0;
  int reset_count_ = 0;
  int reinitialize_count_ = 0;
  // The current run of gated positions: how long it has lasted and the previous one.
  bool in_gated_run_ = false;
  double gated_run_s_ = 0.0;
  double since_last_gated_s_ = 0.0;
  Eigen::Vector3d last_gated_p_ = Eigen::Vector3d::Zero();
  double last_gated_sigma_ = 1.0;
};

}  // namespace skel::predict
