// Segment poses (DESIGN 3.2 and 3.6): each segment learns a reference configuration of its
// markers, then every frame finds its pose X_WS by weighted Horn from that reference to the
// markers' current estimates, measured markers weighing more than predicted ones.
//
// The segment frame S: origin at the reference centroid of its markers, axes those of the world
// at the first complete frame (so R_WS starts at identity). It initialises on its own, as soon
// as all its markers have been measured for `init_frames` consecutive frames, and refines the
// reference over the next `reference_frames` complete frames (each aligned by Horn first, so the
// average is taken in S). A segment with fewer than three markers cannot be posed from its
// markers alone; it takes a third point (the centre of its joint to the parent) through
// SetExtraPoint once that is known.
//
// Real-time contract: construction allocates; Update, SetExtraPoint and Reset do not.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <span>
#include <vector>

#include "core/frame.h"
#include "core/pose/horn.h"

namespace skel::pose {

struct SegmentPoseOptions {
  int init_frames = 3;            // consecutive frames with every marker measured
  int reference_frames = 10;      // complete frames averaged into the reference
  double measured_weight = 1.0;   // Horn weight of a measured marker
  double predicted_weight = 0.2;  // of a marker the predictor filled (rigid, distance, ray, ...)
  double extrapolated_weight = 0.05;  // extrapolated or lost markers
};

enum class SegmentState : std::uint8_t {
  kWaiting,    // not initialised: see waiting_reason()
  kTracked,    // enough markers measured to pose it on their own
  kPredicted,  // the pose rests on predicted markers
  kUnposed,    // initialised, but this frame too few usable points
};
const char* ToString(SegmentState state);

struct SegmentPose {
  SegmentState state = SegmentState::kWaiting;
  Eigen::Matrix3d R_WS = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_WS = Eigen::Vector3d::Zero();
  double residual_mm = 0.0;  // weighted RMS of the Horn fit
  int measured = 0;          // markers measured this frame
};

class SegmentTracker {
 public:
  // `markers`: the segment's marker indices into the frame's estimates.
  SegmentTracker(std::span<const int> markers, const SegmentPoseOptions& options = {});

  // One frame: the predictor's estimates for every marker of the set.
  const SegmentPose& Update(std::span<const MarkerEstimate> estimates);
  // A third point for a segment with fewer than three markers (or a help for any): its position
  // in S and in W this frame, with a Horn weight; weight 0 removes it.
  void SetExtraPoint(const Eigen::Vector3d& p_S, const Eigen::Vector3d& p_W, double weight);
  void Reset();
  // Takes another tracker's learned state (reference, counts, pose) for the same markers under
  // other indices: a marker-set replacement between frames. Not real-time safe.
  void CopyStateFrom(const SegmentTracker& other);

  [[nodiscard]] bool initialized() const { return reference_count_ > 0; }
  [[nodiscard]] const SegmentPose& pose() const { return pose_; }
  // The reference configuration: each marker's position in S (valid once initialised).
  [[nodiscard]] const Eigen::Vector3d& reference(int k) const {
    return reference_[static_cast<std::size_t>(k)];
  }
  [[nodiscard]] int marker_count() const { return static_cast<int>(markers_.size()); }
  [[nodiscard]] const std::vector<int>& markers() const { return markers_; }
  // The pose from this frame's measured markers alone (before any prediction), with an optional
  // extra point (p_S, p_W) as in SetExtraPoint. Not ok when uninitialised or fewer than three
  // points. Does not change the tracker.
  [[nodiscard]] HornResult FitMeasured(std::span<const MarkerInput> inputs,
                                       const Eigen::Vector3d* extra_S = nullptr,
                                       const Eigen::Vector3d* extra_W = nullptr) const;
  // What an uninitialised segment is waiting for: complete frames so far out of init_frames.
  [[nodiscard]] int complete_frames() const { return complete_run_; }

 private:
  void Learn(std::span<const MarkerEstimate> estimates);
  double WeightOf(MarkerState state) const;

  SegmentPoseOptions options_;
  std::vector<int> markers_;
  std::vector<Eigen::Vector3d> reference_;
  int reference_count_ = 0;
  int complete_run_ = 0;
  SegmentPose pose_;
  bool has_extra_ = false;
  Eigen::Vector3d extra_S_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d extra_W_ = Eigen::Vector3d::Zero();
  double extra_weight_ = 0.0;
};

}  // namespace skel::pose
