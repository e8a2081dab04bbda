// One joint of the skeleton, frame by frame (DESIGN 3.3 and 3.6): feeds its CorEstimator from the
// two segment poses, decides when to re-solve, and maps the estimate into the world.
//
// Two modes, fixed at construction by the marker set:
//   - kTwoPoses (SCoRE): the child segment has three or more markers, so both segments have
//     poses of their own. A frame joins the sums with weight 1 when both poses rest on measured
//     markers, predicted_frame_weight when either rests on predicted ones, and not at all when
//     either is unposed; the estimator itself skips frames whose relative rotation has not
//     changed. The hinge prior (the point on a near-hinge axis the estimate settles on) is the
//     child's marker centroid: its origin in the child's frame, and the running mean over the
//     added frames of its position in the parent's frame. (DESIGN 3.3 suggests the midpoint of
//     both centroids; for hips and shoulders that lies half way to the body's midline.)
//   - kSphere: the child has fewer than three markers (the CMU thigh: THI and KNE), so only the
//     parent has a pose of its own. Each child marker measured while the parent is tracked is a
//     point on a sphere about the centre in the parent's frame (Gamage & Lasenby); the centres of
//     up to kMaxSphereMarkers markers are averaged. Once converged, the centre is the child's
//     third point (SkeletonTracker does that).
//
// States: uninitialised until the estimator converges (summary's eigenvalue test, or every
// sphere's), then visible when both segments are tracked from measured markers this frame and
// estimated otherwise. Once converged a joint stays initialised until Reset: a later Solve that
// does not converge (forgetting) keeps the last converged centres.
//
// Real-time contract: every member function except the constructor is allocation-free.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>
#include <vector>

#include "core/frame.h"
#include "core/joints/cor_estimator.h"
#include "core/pose/segment_pose.h"

namespace skel::joints {

struct JointTrackerOptions {
  CorEstimator::Options estimator;
  double predicted_frame_weight = 0.1;  // frame weight when a pose rests on predicted markers
  // The mapped centre: weight of a pose from measured markers and of one from predicted markers.
  double tracked_output_weight = 1.0;
  double predicted_output_weight = 0.2;
};

class JointTracker {
 public:
  enum class Mode : std::uint8_t { kTwoPoses, kSphere };
  static constexpr int kMaxSphereMarkers = 2;

  // `child_markers`: the child's marker indices into the frame's estimates. kSphere uses the
  // first kMaxSphereMarkers of them until UseSphere picks others.
  JointTracker(Mode mode, std::span<const int> child_markers, const JointTrackerOptions& options);

  // Switches to kSphere (forgetting everything) on the child's markers at these positions in
  // its list: for a child whose markers are (nearly) collinear, which cannot be posed alone.
  void UseSphere(std::span<const int> slots);
  // Back to kTwoPoses (forgetting everything).
  void UseTwoPoses() {
    Reset();
    mode_ = Mode::kTwoPoses;
    sphere_count_ = 0;
  }

  // Feeds one frame. Returns true when the sums changed (a Solve is due).
  bool Observe(const pose::SegmentPose& parent, const pose::SegmentPose& child,
               std::span<const MarkerEstimate> estimates);
  // Re-solves from the sums; cheap enough for a few joints per frame (a 6x6 eigen problem).
  void Solve();
  // This frame's centre in the world from whichever poses are usable. `out` keeps its last
  // position when neither is (state estimated).
  void Output(const pose::SegmentPose& parent, const pose::SegmentPose& child,
              JointEstimate& out) const;
  void Reset();
  // Takes another tracker's sums and estimate (same joint, markers under other indices).
  void CopyStateFrom(const JointTracker& other);

  [[nodiscard]] Mode mode() const { return mode_; }
  [[nodiscard]] bool converged() const { return converged_; }
  // The centre in the parent's frame (both modes) and in the child's (kTwoPoses only).
  [[nodiscard]] const Eigen::Vector3d& c_parent() const { return c_A_; }
  [[nodiscard]] const Eigen::Vector3d& c_child() const { return c_B_; }
  // kSphere: the sphere radius of child marker k (its constant distance from the centre).
  [[nodiscard]] double sphere_radius(int k) const { return radius_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] int sphere_marker_count() const { return sphere_count_; }
  // kSphere: the position of sphere marker k in the child's marker list.
  [[nodiscard]] int sphere_slot(int k) const { return sphere_slot_[static_cast<std::size_t>(k)]; }
  // Counts the Solves that changed the estimate (so users can refresh what they derived).
  [[nodiscard]] int revision() const { return revision_; }
  [[nodiscard]] int sphere_marker(int k) const {
    return child_list_[static_cast<std::size_t>(sphere_slot_[static_cast<std::size_t>(k)])];
  }
  [[nodiscard]] const CorEstimator& estimator(int k = 0) const {
    return estimators_[static_cast<std::size_t>(k)];
  }
  // Convergence measure in [0, inf): the weakest observed eigenvalue over the threshold (>= 1
  // once converged; the sphere mode takes the smallest over its markers).
  [[nodiscard]] double convergence() const { return convergence_; }
  [[nodiscard]] int frames_added() const;

 private:
  static bool Usable(const pose::SegmentPose& pose) {
    return pose.state == pose::SegmentState::kTracked ||
           pose.state == pose::SegmentState::kPredicted;
  }

  Mode mode_;
  JointTrackerOptions options_;
  std::vector<int> child_list_;                       // the child's markers
  std::array<int, kMaxSphereMarkers> sphere_slot_{};  // kSphere: positions in child_list_
  int sphere_count_ = 0;
  std::array<CorEstimator, kMaxSphereMarkers> estimators_;
  // Hinge prior: running sums of the centroid midpoint in each frame.
  Eigen::Vector3d prior_A_sum_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prior_B_sum_ = Eigen::Vector3d::Zero();
  double prior_weight_ = 0.0;

  bool converged_ = false;
  int revision_ = 0;
  double convergence_ = 0.0;
  Eigen::Vector3d c_A_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d c_B_ = Eigen::Vector3d::Zero();
  std::array<double, kMaxSphereMarkers> radius_{};
};

const char* ToString(JointTracker::Mode mode);

}  // namespace skel::joints
