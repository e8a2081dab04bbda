#include "core/joints/joint_tracker.h"

#include <algorithm>
#include <limits>

namespace skel::joints {

const char* ToString(JointTracker::Mode mode) {
  return mode == JointTracker::Mode::kSphere ? "sphere" : "two-poses";
}

JointTracker::JointTracker(Mode mode, std::span<const int> child_markers,
                           const JointTrackerOptions& options)
    : mode_(mode), options_(options), child_list_(child_markers.begin(), child_markers.end()) {
  for (auto& e : estimators_) e = CorEstimator(options.estimator);
  if (mode_ == Mode::kSphere) {
    sphere_count_ = static_cast<int>(
        std::min<std::size_t>(child_list_.size(), static_cast<std::size_t>(kMaxSphereMarkers)));
    for (int k = 0; k < sphere_count_; ++k) sphere_slot_[static_cast<std::size_t>(k)] = k;
  }
}

void JointTracker::UseSphere(std::span<const int> slots) {
  Reset();
  mode_ = Mode::kSphere;
  sphere_count_ = 0;
  for (int slot : slots) {
    if (sphere_count_ == kMaxSphereMarkers || slot < 0 ||
        static_cast<std::size_t>(slot) >= child_list_.size()) {
      continue;
    }
    sphere_slot_[static_cast<std::size_t>(sphere_count_++)] = slot;
  }
}

int JointTracker::frames_added() const {
  if (mode_ == Mode::kTwoPoses) return estimators_[0].summary().frames_added;
  int n = 0;
  for (int k = 0; k < sphere_count_; ++k) {
    n += estimators_[static_cast<std::size_t>(k)].sphere_summary().points_added;
  }
  return n;
}

bool JointTracker::Observe(const pose::SegmentPose& parent, const pose::SegmentPose& child,
                           std::span<const MarkerEstimate> estimates) {
  if (mode_ == Mode::kSphere) {
    if (parent.state != pose::SegmentState::kTracked) return false;
    bool added = false;
    for (int k = 0; k < sphere_count_; ++k) {
      const MarkerEstimate& e = estimates[static_cast<std::size_t>(sphere_marker(k))];
      if (e.state != MarkerState::kMeasured) continue;
      added = estimators_[static_cast<std::size_t>(k)].AddPoint(
                  parent.R_WS, parent.p_WS, e.p_WM, 1.0) == CorEstimator::AddResult::kAdded ||
              added;
    }
    return added;
  }
  // A pose with no measured marker at all rests wholly on prediction, and that prediction on
  // this very joint (its anchors): adding it would feed the estimate back into itself.
  if (!Usable(parent) || !Usable(child) || parent.measured == 0 || child.measured == 0) {
    return false;
  }
  const bool both_tracked =
      parent.state == pose::SegmentState::kTracked && child.state == pose::SegmentState::kTracked;
  const double weight = both_tracked ? 1.0 : options_.predicted_frame_weight;
  if (estimators_[0].AddFrame(parent.R_WS, parent.p_WS, child.R_WS, child.p_WS, weight) !=
      CorEstimator::AddResult::kAdded) {
    return false;
  }
  // The hinge prior: the child's marker centroid (its origin), in each frame. A limb's markers
  // ring its long axis, which runs through the joint, so the centroid is level with the joint
  // along a hinge axis; the midpoint of both centroids is not, for joints at the side of the
  // trunk (hips, shoulders: half way to the body's midline).
  prior_A_sum_ += weight * (parent.R_WS.transpose() * (child.p_WS - parent.p_WS));
  prior_weight_ += weight;
  estimators_[0].SetPrior(prior_A_sum_ / prior_weight_, prior_B_sum_ / prior_weight_);
  return true;
}

void JointTracker::Solve() {
  if (mode_ == Mode::kTwoPoses) {
    const CorEstimator::Summary& s = estimators_[0].Solve();
    const int observed = std::min(s.unobserved_directions, 5);
    const double weakest = observed == 0 ? s.smallest_eigenvalue : s.second_eigenvalue;
    convergence_ = std::max(0.0, weakest) / options_.estimator.min_eigenvalue;
    if (s.converged) {
      converged_ = true;
      ++revision_;
      c_A_ = s.c_A;
      c_B_ = s.c_B;
    }
    return;
  }
  bool all = sphere_count_ > 0;
  double weakest = std::numeric_limits<double>::infinity();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int k = 0; k < sphere_count_; ++k) {
    const CorEstimator::SphereSummary& s = estimators_[static_cast<std::size_t>(k)].SolveSphere();
    all = all && s.converged;
    weakest = std::min(weakest, s.smallest_eigenvalue_mm2);
    sum += s.c_A;
  }
  convergence_ = sphere_count_ > 0
                     ? std::max(0.0, weakest) / options_.estimator.sphere_min_eigenvalue_mm2
                     : 0.0;
  if (!all) return;
  converged_ = true;
  ++revision_;
  c_A_ = sum / sphere_count_;
  for (int k = 0; k < sphere_count_; ++k) {
    // Each marker's own sphere radius: its constant distance from the centre.
    radius_[static_cast<std::size_t>(k)] =
        estimators_[static_cast<std::size_t>(k)].sphere_summary().radius_mm;
  }
}

void JointTracker::Output(const pose::SegmentPose& parent, const pose::SegmentPose& child,
                          JointEstimate& out) const {
  if (!converged_) {
    out.state = JointState::kUninitialised;
    return;
  }
  // A pose with no measured marker counts only when the other one is no better.
  const auto weight_of = [this](const pose::SegmentPose& p, const pose::SegmentPose& other) {
    if (p.state == pose::SegmentState::kTracked) return options_.tracked_output_weight;
    if (p.state != pose::SegmentState::kPredicted) return 0.0;
    if (p.measured == 0 && (other.measured > 0 || other.state == pose::SegmentState::kTracked)) {
      return 0.0;
    }
    return options_.predicted_output_weight;
  };
  const double wa = weight_of(parent, child);
  const double wb = mode_ == Mode::kTwoPoses ? weight_of(child, parent) : 0.0;
  if (wa + wb > 0.0) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    if (wa > 0.0) p += wa * (parent.R_WS * c_A_ + parent.p_WS);
    if (wb > 0.0) p += wb * (child.R_WS * c_B_ + child.p_WS);
    out.p_WJ = p / (wa + wb);
  }
  const bool visible =
      parent.state == pose::SegmentState::kTracked && child.state == pose::SegmentState::kTracked;
  out.state = visible ? JointState::kVisible : JointState::kEstimated;
}

void JointTracker::CopyStateFrom(const JointTracker& other) {
  std::vector<int> markers = std::move(child_list_);
  *this = other;
  child_list_ = std::move(markers);
}

void JointTracker::Reset() {
  for (auto& e : estimators_) e.Reset();
  prior_A_sum_.setZero();
  prior_B_sum_.setZero();
  prior_weight_ = 0.0;
  converged_ = false;
  convergence_ = 0.0;
  c_A_.setZero();
  c_B_.setZero();
  radius_.fill(0.0);
}

}  // namespace skel::joints
