// The solver's marker predictor (DESIGN 3.1).
#include <cmath>

#include "core/predict/internal/predictors.h"

namespace skel::predict::internal {

UkfPredictor::UkfPredictor(const MarkerSet& markers, const PredictorOptions& options)
    : ContextPredictor(markers, options) {
  MarkerFilter::Options filter = options.filter;
  filter.lost_after_s = options.lost_after_s;
  filters_.assign(markers.markers().size(), MarkerFilter(filter));
}

void UkfPredictor::ResetMarker(int marker) {
  filters_[static_cast<std::size_t>(marker)].Clear();
  context_.ForgetMarker(marker);
}

void UkfPredictor::TakeOwnStates(const ContextPredictor& from, std::span<const int> old_of_new) {
  const auto& other = static_cast<const UkfPredictor&>(from);
  for (std::size_t m = 0; m < filters_.size() && m < old_of_new.size(); ++m) {
    if (old_of_new[m] >= 0) filters_[m] = other.filters_[static_cast<std::size_t>(old_of_new[m])];
  }
}

void UkfPredictor::Step(const MarkerFrame& in, std::span<MarkerEstimate> out) {
  context_.BeginFrame(in, counters_);
  for (int m = 0; m < context_.size(); ++m) out[static_cast<std::size_t>(m)] = StepMarker(m);
  context_.EndFrame(out);
  anchors_ = {};
}

MarkerEstimate UkfPredictor::StepMarker(int m) {
  MarkerFilter& filter = filters_[static_cast<std::size_t>(m)];
  const MarkerInput& input = context_.input(m);
  const double sigma = options_.measurement_sigma_mm;
  if (!filter.initialized()) {
    if (input.measured && filter.Initialize(input.p_WM, sigma)) {
      return {input.p_WM, MarkerState::kMeasured};
    }
    return {};
  }
  // A lost marker is held where it was lost: pure prediction that long is no longer informative.
  if (!filter.lost() || input.measured) {
    const PredictSummary predicted = filter.Predict(context_.dt());
    counters_.filter_resets += predicted.reset ? 1 : 0;
  }

  const auto unconstrained = [&]() -> MarkerEstimate {
    return {filter.position(), filter.lost() ? MarkerState::kLost : MarkerState::kExtrapolated};
  };
  Measurement z;
  MarkerState constrained = MarkerState::kExtrapolated;
  if (input.measured) {
    z.SetPosition(input.p_WM, sigma);
  } else {
    Eigen::Vector3d p;
    double rigid_sigma = 0.0;
    if (context_.RigidTransfer(m, &p, &rigid_sigma)) {
      z.SetPosition(p, rigid_sigma);
      constrained = MarkerState::kRigid;
    } else {
      // Fewer than three measured neighbours leave the marker free on a sphere or a circle
      // around them (less so with a joint marker's three across two segments), and none leave
      // it free altogether. Loose position priors say where: the partial
      // rigid fill from those neighbours (smallest rotation from two, shift from one) and the
      // rigid motion of the nearest tracked segment of the tree; the distances pin the rest.
      const int neighbours = context_.MeasuredNeighbours(m);
      const int distances = context_.AddDistanceConstraints(m, &z);
      double information = 0.0;
      Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
      if (neighbours > 0 && context_.PartialRigidTransfer(m, &p)) {
        const double s =
            neighbours >= 2 ? options_.partial_rigid_sigma_mm : options_.shift_sigma_mm;
        information += 1.0 / (s * s);
        weighted += p / (s * s);
      }
      // Joint centres to tracked neighbours of a hidden segment (sorted by marker): more
      // distance constraints, and the prior that came with them (the hidden segment's own pose,
      // carried by its joint centres).
      int anchored = 0;
      const JointAnchor* anchor_prior = nullptr;
      for (const JointAnchor& a : anchors_) {
        if (a.marker > m) break;
        if (a.marker != m) continue;
        anchored += z.AddDistance(a.p_W, a.distance_mm, options_.joint_anchor_sigma_mm) ? 1 : 0;
        if (a.has_prior) anchor_prior = &a;
      }
      if (anchor_prior != nullptr) p = anchor_prior->prior_W;
      if (neighbours < options_.skeleton_prior_below_neighbours &&
          (anchor_prior != nullptr || context_.SkeletonTransfer(m, &p))) {
        const double since = context_.seconds_since_measured(m);
        const double s = anchor_prior != nullptr
                             ? options_.anchor_prior_sigma_floor_mm +
                                   options_.anchor_prior_sigma_growth_mm_per_s * since
                             : options_.skeleton_sigma_floor_mm +
                                   options_.skeleton_sigma_growth_mm_per_s * since;
        information += 1.0 / (s * s);
        weighted += p / (s * s);
        constrained = MarkerState::kSkeleton;
      }
      if (information > 0.0) z.SetPosition(weighted / information, 1.0 / std::sqrt(information));
      if (distances > 0) constrained = MarkerState::kDistance;
      if (anchored > 0) constrained = MarkerState::kSkeleton;
    }
    if (input.has_ray) {
      z.SetRay(input.ray_p_WO, input.ray_u_W, options_.ray_sigma_mm);
      if (constrained == MarkerState::kExtrapolated) constrained = MarkerState::kRay;
    }
  }
  if (z.empty()) return unconstrained();
  const UpdateSummary s = filter.Update(z);
  counters_.filter_resets += s.reset ? 1 : 0;
  bool distance_used = false;
  for (Fusion d : s.distances) {
    counters_.gated += d == Fusion::kGated ? 1 : 0;
    distance_used = distance_used || d == Fusion::kFused;
  }
  counters_.gated += (s.position == Fusion::kGated) + (s.ray == Fusion::kGated);
  if (input.measured) {
    // A gated position is a spike or a swap; if it persists the filter takes it as a real move
    // and re-initialises there (Options::reinitialize_after_gated_s).
    counters_.reinitialised += s.reinitialized ? 1 : 0;
    if (s.position == Fusion::kFused || s.reinitialized)
      return {input.p_WM, MarkerState::kMeasured};
    return {filter.position(), MarkerState::kExtrapolated};
  }
  if (!s.fused()) return unconstrained();
  if (constrained == MarkerState::kDistance || constrained == MarkerState::kRigid ||
      constrained == MarkerState::kSkeleton) {
    const bool position_used = s.position == Fusion::kFused;
    if (!position_used && !distance_used)
      constrained = s.ray == Fusion::kFused ? MarkerState::kRay : MarkerState::kExtrapolated;
  }
  return {filter.position(), constrained};
}

}  // namespace skel::predict::internal
