#include "core/pose/segment_pose.h"

#include <algorithm>

namespace skel::pose {

const char* ToString(SegmentState state) {
  switch (state) {
    case SegmentState::kWaiting:
      return "waiting";
    case SegmentState::kTracked:
      return "tracked";
    case SegmentState::kPredicted:
      return "predicted";
    case SegmentState::kUnposed:
      break;
  }
  return "unposed";
}

SegmentTracker::SegmentTracker(std::span<const int> markers, const SegmentPoseOptions& options)
    : options_(options),
      markers_(markers.begin(), markers.end()),
      reference_(markers.size(), Eigen::Vector3d::Zero()) {}

void SegmentTracker::Reset() {
  reference_count_ = 0;
  complete_run_ = 0;
  pose_ = {};
  has_extra_ = false;
}

void SegmentTracker::CopyStateFrom(const SegmentTracker& other) {
  std::vector<int> markers = std::move(markers_);
  *this = other;
  markers_ = std::move(markers);
}

HornResult SegmentTracker::FitMeasured(std::span<const MarkerInput> inputs,
                                       const Eigen::Vector3d* extra_S,
                                       const Eigen::Vector3d* extra_W) const {
  if (!initialized()) return {};
  std::array<Eigen::Vector3d, kMaxHornPoints> a;
  std::array<Eigen::Vector3d, kMaxHornPoints> b;
  int count = 0;
  if (extra_S != nullptr && extra_W != nullptr) {
    a[0] = *extra_S;
    b[0] = *extra_W;
    count = 1;
  }
  for (std::size_t k = 0; k < markers_.size() && count < kMaxHornPoints; ++k) {
    const MarkerInput& m = inputs[static_cast<std::size_t>(markers_[k])];
    if (!m.measured || !m.p_WM.allFinite()) continue;
    a[static_cast<std::size_t>(count)] = reference_[k];
    b[static_cast<std::size_t>(count)] = m.p_WM;
    ++count;
  }
  if (count < 3) return {};
  return AbsoluteOrientation(a.data(), b.data(), nullptr, count);
}

void SegmentTracker::SetExtraPoint(const Eigen::Vector3d& p_S, const Eigen::Vector3d& p_W,
                                   double weight) {
  has_extra_ = weight > 0.0 && p_S.allFinite() && p_W.allFinite();
  extra_S_ = p_S;
  extra_W_ = p_W;
  extra_weight_ = weight;
}

double SegmentTracker::WeightOf(MarkerState state) const {
  switch (state) {
    case MarkerState::kMeasured:
      return options_.measured_weight;
    case MarkerState::kRigid:
    case MarkerState::kDistance:
    case MarkerState::kRay:
    case MarkerState::kSkeleton:
      return options_.predicted_weight;
    case MarkerState::kExtrapolated:
    case MarkerState::kLost:
      return options_.extrapolated_weight;
    case MarkerState::kUnknown:
      break;
  }
  return 0.0;
}

// Adds one complete frame to the reference: the first defines S (world axes, origin at the
// centroid); later ones are aligned onto the running reference by Horn and averaged in S.
void SegmentTracker::Learn(std::span<const MarkerEstimate> estimates) {
  const std::size_t n = markers_.size();
  std::array<Eigen::Vector3d, kMaxHornPoints> current;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n && k < kMaxHornPoints; ++k) {
    current[k] = estimates[static_cast<std::size_t>(markers_[k])].p_WM;
    centroid += current[k];
  }
  centroid /= static_cast<double>(n);
  if (reference_count_ == 0) {
    for (std::size_t k = 0; k < n; ++k) reference_[k] = current[k] - centroid;
    reference_count_ = 1;
    return;
  }
  if (n < 3) return;  // two markers cannot be aligned: the first complete frame stays
  const HornResult fit =
      AbsoluteOrientation(reference_.data(), current.data(), nullptr,
                          static_cast<int>(std::min(n, static_cast<std::size_t>(kMaxHornPoints))));
  if (!fit.ok) return;
  // The frame's markers in S, averaged in; then re-centre so the origin stays the centroid.
  ++reference_count_;
  const double a = 1.0 / reference_count_;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d p_S = fit.R_CA.transpose() * (current[k] - fit.t);
    reference_[k] += a * (p_S - reference_[k]);
    mean += reference_[k];
  }
  mean /= static_cast<double>(n);
  for (std::size_t k = 0; k < n; ++k) reference_[k] -= mean;
}

const SegmentPose& SegmentTracker::Update(std::span<const MarkerEstimate> estimates) {
  const std::size_t n = markers_.size();
  int measured = 0;
  for (int m : markers_)
    measured += estimates[static_cast<std::size_t>(m)].state == MarkerState::kMeasured;
  pose_.measured = measured;
  const bool complete = measured == static_cast<int>(n);
  complete_run_ = complete ? complete_run_ + 1 : 0;
  if (complete && complete_run_ >= options_.init_frames &&
      reference_count_ < options_.reference_frames) {
    Learn(estimates);
  }
  if (!initialized()) {
    pose_.state = SegmentState::kWaiting;
    return pose_;
  }

  std::array<Eigen::Vector3d, kMaxHornPoints> a;
  std::array<Eigen::Vector3d, kMaxHornPoints> b;
  std::array<double, kMaxHornPoints> w;
  int count = 0;
  for (std::size_t k = 0; k < n && count < kMaxHornPoints; ++k) {
    const MarkerEstimate& e = estimates[static_cast<std::size_t>(markers_[k])];
    const double weight = WeightOf(e.state);
    if (weight <= 0.0) continue;
    a[static_cast<std::size_t>(count)] = reference_[k];
    b[static_cast<std::size_t>(count)] = e.p_WM;
    w[static_cast<std::size_t>(count)] = weight;
    ++count;
  }
  if (has_extra_ && count < kMaxHornPoints) {
    a[static_cast<std::size_t>(count)] = extra_S_;
    b[static_cast<std::size_t>(count)] = extra_W_;
    w[static_cast<std::size_t>(count)] = extra_weight_;
    ++count;
  }
  const HornResult fit = AbsoluteOrientation(a.data(), b.data(), w.data(), count);
  if (!fit.ok) {
    pose_.state = SegmentState::kUnposed;
    return pose_;
  }
  pose_.R_WS = fit.R_CA;
  pose_.p_WS = fit.t;
  pose_.residual_mm = fit.rms_residual_mm;
  // Tracked when the measured markers alone would pose it (three, or all of a smaller segment).
  pose_.state = measured >= std::min<int>(3, static_cast<int>(n)) ? SegmentState::kTracked
                                                                  : SegmentState::kPredicted;
  return pose_;
}

}  // namespace skel::pose
