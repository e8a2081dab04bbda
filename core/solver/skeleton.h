// The skeleton state of the solver: a pose per segment and a centre per joint of the marker set
// (DESIGN 3.2, 3.3, 3.6), each initialising on its own, each resettable, with the joint centres
// handed back to the marker predictor as anchors for wholly hidden segments (DESIGN 3.1 item 5).
//
// Per frame the solver calls, in this order:
//   1. PrepareAnchors(in): for every initialised segment none of whose markers is measured, the
//      converged joints to neighbours posed from measured markers this frame give anchors (the
//      centre's position now and its known distance to each of the hidden segment's markers);
//   2. the predictor's Step, with those anchors;
//   3. Update(estimates): segment poses in tree order (a segment with fewer than three markers
//      gets its parent joint's centre as a third point once that joint has converged), then
//      every joint observes its two poses, at most `max_solves_per_frame` joints re-solve (round
//      robin over those whose sums changed), and every joint writes its centre.
//
// What a part is waiting for: segments count complete frames (all markers measured) up to
// SegmentPoseOptions::init_frames; a two-marker segment also waits for its parent joint; joints
// wait for both segments, then for motion (the convergence measure rises to 1). Describe() spells
// it out for operators.
//
// Real-time contract: construction and Describe() allocate; PrepareAnchors, Update and the
// resets do not.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/joints/joint_tracker.h"
#include "core/markerset/markerset.h"
#include "core/pose/segment_pose.h"
#include "core/predict/predictor.h"

namespace skel {

struct SkeletonOptions {
  pose::SegmentPoseOptions segment;
  joints::JointTrackerOptions joint;
  int max_solves_per_frame = 3;
  // Horn weight of the parent joint's centre as the third point of a two-marker segment.
  double joint_point_weight = 1.0;
  // A segment of three or more markers whose reference is this close to a line (second
  // eigenvalue of the markers' scatter about their centroid, per marker, mm^2) is posed like a
  // two-marker segment: with its parent joint's centre, found by a sphere fit. The CMU limb
  // triads (SHO UPA ELB, KNE SHN ANK) are 2-16 mm off their line.
  double collinear_spread_mm2 = 200.0;

  bool IsValid(std::string* why) const;
};

// Why a segment or joint is not yet initialised.
enum class WaitingFor : std::uint8_t {
  kNothing,      // initialised
  kMarkers,      // segment: complete frames so far < init_frames
  kParentJoint,  // two-marker segment: its parent joint has not converged
  kSegments,     // joint: a segment is not initialised
  kMotion,       // joint: both segments tracked, not enough range of motion yet
};
const char* ToString(WaitingFor what);

class SkeletonTracker {
 public:
  SkeletonTracker(const MarkerSet& markers, const SkeletonOptions& options);

  std::span<const predict::JointAnchor> PrepareAnchors(const MarkerFrame& in);
  void Update(std::span<const MarkerEstimate> estimates);

  // Resets; they take effect from the next frame. The caller resets the affected markers'
  // filters (the Solver does).
  void Reset();
  void ResetSegment(int segment);
  void ResetJoint(int joint);

  [[nodiscard]] std::span<const pose::SegmentPose> segments() const { return poses_; }
  [[nodiscard]] std::span<const JointEstimate> joints() const { return joints_; }
  [[nodiscard]] const joints::JointTracker& joint_tracker(int j) const {
    return joint_trackers_[static_cast<std::size_t>(j)];
  }
  [[nodiscard]] WaitingFor segment_waiting(int s) const;
  [[nodiscard]] WaitingFor joint_waiting(int j) const;
  // One line per segment and joint: "r_knee: waiting for motion (convergence 0.42, 17 frames)".
  [[nodiscard]] std::vector<std::string> Describe() const;
  [[nodiscard]] const SkeletonOptions& options() const { return options_; }

  // Moves the state of every segment of `from` whose name and markers (keys, in order) are the
  // same in this tracker's set, and of every joint whose two segments were moved. Allocation
  // is allowed (between frames). `from_markers` is the set `from` was built with.
  void TakeStateFrom(const SkeletonTracker& from, const MarkerSet& from_markers,
                     const MarkerSet& markers);

 private:
  void PosePrepared(int segment, const MarkerFrame& in);
  void UpdateJointPoint(int segment, std::span<const MarkerEstimate> estimates);
  void CheckCollinear(int segment);
  void RefreshJointPoint(int segment);

  SkeletonOptions options_;
  std::size_t marker_count_ = 0;  // markers the set's segments refer to (frames must have them)
  std::vector<pose::SegmentTracker> trackers_;
  std::vector<joints::JointTracker> joint_trackers_;
  std::vector<int> joint_parent_, joint_child_;
  std::vector<int> order_;                        // segments, parents before children
  std::vector<int> parent_joint_;                 // per segment: the joint to its parent, or -1
  std::vector<std::vector<int>> segment_joints_;  // per segment: every joint touching it

  std::vector<pose::SegmentPose> poses_;
  std::vector<JointEstimate> joints_;
  std::vector<char> pending_solve_;
  int solve_cursor_ = 0;

  // Segments posed with their parent joint's centre (fewer than three markers, or collinear
  // ones), and that centre in the segment's frame once fixed.
  std::vector<char> needs_joint_point_;
  std::vector<char> collinear_checked_;
  std::vector<char> has_joint_point_;
  std::vector<Eigen::Vector3d> joint_point_S_;
  std::vector<int> joint_point_revision_;  // the parent joint's revision it was derived from

  // Anchors: the per-frame list, and the poses of neighbours from measured markers only.
  std::vector<predict::JointAnchor> anchors_;
  std::vector<char> prepared_;  // 0 not tried, 1 posed, 2 not posable, 3 hidden: its prior
  std::vector<pose::HornResult> prepared_pose_;
  // Per hidden segment: the joint whose neighbour leads its prior (-1: not hidden), and the
  // segment's and that neighbour's orientations in the last frame before.
  std::vector<int> hidden_lead_;
  std::vector<Eigen::Matrix3d> hidden_R_S_;
  std::vector<Eigen::Matrix3d> hidden_R_N_;
};

}  // namespace skel
