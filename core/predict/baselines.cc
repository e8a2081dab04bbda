// The baselines the UKF predictor must beat (DESIGN 3.1), behind the same interface.
#include <cmath>

#include "core/predict/internal/predictors.h"

namespace skel::predict::internal {

ConstantVelocityPredictor::ConstantVelocityPredictor(const MarkerSet& markers,
                                                     const PredictorOptions& options)
    : ContextPredictor(markers, options), tracks_(markers.markers().size()) {}

void ConstantVelocityPredictor::ResetMarker(int marker) {
  tracks_[static_cast<std::size_t>(marker)] = {};
  context_.ForgetMarker(marker);
}

void ConstantVelocityPredictor::TakeOwnStates(const ContextPredictor& from,
                                              std::span<const int> old_of_new) {
  const auto& other = static_cast<const ConstantVelocityPredictor&>(from);
  for (std::size_t m = 0; m < tracks_.size() && m < old_of_new.size(); ++m) {
    if (old_of_new[m] >= 0) tracks_[m] = other.tracks_[static_cast<std::size_t>(old_of_new[m])];
  }
}

void ConstantVelocityPredictor::Step(const MarkerFrame& in, std::span<MarkerEstimate> out) {
  context_.BeginFrame(in, counters_);
  const double dt = context_.dt();
  const double q = options_.cv_acceleration_psd;
  const double r = options_.measurement_sigma_mm * options_.measurement_sigma_mm;
  const double v0 = options_.filter.initial_velocity_sigma * options_.filter.initial_velocity_sigma;
  for (int m = 0; m < context_.size(); ++m) {
    Track& t = tracks_[static_cast<std::size_t>(m)];
    MarkerEstimate& e = out[static_cast<std::size_t>(m)];
    const bool measured = context_.measured(m);
    const Eigen::Vector3d& z = context_.input(m).p_WM;
    if (!t.initialized) {
      if (measured) {
        for (int a = 0; a < 3; ++a) t.axis[a] = {z[a], 0.0, r, 0.0, v0};
        t.initialized = true;
        e = {z, MarkerState::kMeasured};
      } else {
        e = {};
      }
      continue;
    }
    const bool lost = !measured && context_.seconds_since_measured(m) > options_.lost_after_s;
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) {
      Axis& x = t.axis[a];
      if (!lost) {
        // Predict: F = [[1, dt], [0, 1]], Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]].
        x.p += dt * x.v;
        const double pp = x.ppp + 2 * dt * x.ppv + dt * dt * x.pvv + q * dt * dt * dt / 3;
        const double pv = x.ppv + dt * x.pvv + q * dt * dt / 2;
        const double vv = x.pvv + q * dt;
        x.ppp = pp;
        x.ppv = pv;
        x.pvv = vv;
      }
      if (measured) {
        const double s = x.ppp + r;
        const double kp = x.ppp / s;
        const double kv = x.ppv / s;
        const double innovation = z[a] - x.p;
        x.p += kp * innovation;
        x.v += kv * innovation;
        const double pp = (1 - kp) * x.ppp;
        const double pv = (1 - kp) * x.ppv;
        const double vv = x.pvv - kv * x.ppv;
        x.ppp = pp;
        x.ppv = pv;
        x.pvv = vv;
      }
      p[a] = x.p;
    }
    if (measured) {
      e = {z, MarkerState::kMeasured};
    } else {
      e = {p, lost ? MarkerState::kLost : MarkerState::kExtrapolated};
    }
  }
  context_.EndFrame(out);
}

FillPredictor::FillPredictor(const MarkerSet& markers, const PredictorOptions& options, Mode mode)
    : ContextPredictor(markers, options), mode_(mode), last_(markers.markers().size()) {}

const char* FillPredictor::name() const {
  switch (mode_) {
    case Mode::kHold:
      return "hold";
    case Mode::kRigid:
      return "rigid";
    case Mode::kSkeletonRigid:
      break;
  }
  return "skeleton-rigid";
}

void FillPredictor::ResetMarker(int marker) {
  last_[static_cast<std::size_t>(marker)] = {};
  context_.ForgetMarker(marker);
}

void FillPredictor::TakeOwnStates(const ContextPredictor& from, std::span<const int> old_of_new) {
  const auto& other = static_cast<const FillPredictor&>(from);
  for (std::size_t m = 0; m < last_.size() && m < old_of_new.size(); ++m) {
    if (old_of_new[m] >= 0) last_[m] = other.last_[static_cast<std::size_t>(old_of_new[m])];
  }
}

bool FillPredictor::Transfer(int m, Eigen::Vector3d* p, MarkerState* state) const {
  if (mode_ == Mode::kHold) return false;
  double sigma = 0.0;
  if (mode_ == Mode::kSkeletonRigid && context_.MeasuredNeighbours(m) < 2 &&
      context_.SkeletonTransfer(m, p)) {
    *state = MarkerState::kSkeleton;
    return true;
  }
  *state = MarkerState::kRigid;
  return context_.RigidTransfer(m, p, &sigma) || context_.PartialRigidTransfer(m, p);
}

void FillPredictor::Step(const MarkerFrame& in, std::span<MarkerEstimate> out) {
  context_.BeginFrame(in, counters_);
  for (int m = 0; m < context_.size(); ++m) {
    MarkerEstimate& last = last_[static_cast<std::size_t>(m)];
    Eigen::Vector3d p;
    MarkerState state = MarkerState::kRigid;
    if (context_.measured(m)) {
      last = {context_.input(m).p_WM, MarkerState::kMeasured};
    } else if (last.state != MarkerState::kUnknown) {
      if (Transfer(m, &p, &state)) {
        last = {p, state};
      } else {
        last.state = context_.seconds_since_measured(m) > options_.lost_after_s
                         ? MarkerState::kLost
                         : MarkerState::kExtrapolated;
      }
    }
    out[static_cast<std::size_t>(m)] = last;
  }
  context_.EndFrame(out);
}

}  // namespace skel::predict::internal
