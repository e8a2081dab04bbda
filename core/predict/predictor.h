// Marker prediction behind one interface: the variable-turn UKF of DESIGN 3.1 ("ukf") and the
// baselines it must beat ("hold", "cv", "rigid", "skeleton-rigid"), selectable by name.
//
// Every frame, Step() takes the markers of one frame (in the marker set's order, some missing)
// and writes one estimate per marker with its state (see core/frame.h). It looks only at this
// frame and the past: what the daemon does live, `skel solve` does offline.
//
// Bad input is data, not an error: a marker flagged measured whose coordinates are NaN,
// infinite or absurd (beyond Options::max_abs_coordinate_mm) is treated as missing and
// counted; a frame with the wrong number of markers is not fused at all (every marker is
// predicted) and counted; a frame time that does not advance is replaced by the nominal
// interval and counted. Nothing of that can corrupt the filters.
//
// Real-time contract: construction allocates; Step, ResetMarker and Reset do not allocate,
// lock, log or throw.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/frame.h"
#include "core/markerset/markerset.h"
#include "core/predict/marker_filter.h"

namespace skel::predict {

struct PredictorOptions {
  double rate_hz = 120.0;              // nominal frame rate, used when frame times are unusable
  double measurement_sigma_mm = 1.0;   // noise of a measured marker
  double max_abs_coordinate_mm = 1e5;  // beyond this (100 m) a coordinate is absurd
  double lost_after_s = 2.0;           // missing and unconstrained this long: "lost", held
  // Rigid transfer and distance constraints: sigma = sqrt(observed spread^2 + floor^2).
  double rigid_sigma_floor_mm = 2.0;
  double distance_sigma_floor_mm = 2.0;
  int min_distance_samples = 10;  // frames with both markers measured before a d_ij is used
  // With 1-2 measured neighbours, the partial rigid fill (smallest rotation from 2, shift from 1)
  // is fused as a loose position prior with these sigmas.
  double partial_rigid_sigma_mm = 15.0;
  double shift_sigma_mm = 60.0;
  // A single camera's ray: the marker's distance from the line, per perpendicular direction.
  double ray_sigma_mm = 2.0;
  // Whole segment hidden: the position from the nearest tracked segment's rigid motion is a
  // prior whose sigma grows from the floor by this much per second since the marker was seen.
  double skeleton_sigma_floor_mm = 10.0;
  double skeleton_sigma_growth_mm_per_s = 10.0;
  // The nearest tracked segment's prior is used while fewer than this many of the marker's own
  // segment neighbours are measured (0: never, 1: whole segment hidden only, 3: always).
  int skeleton_prior_below_neighbours = 2;
  // A joint centre given as an anchor (MarkerPredictor::SetAnchors): the sigma of the marker's
  // distance from it (skin motion and the centre's own error).
  double joint_anchor_sigma_mm = 5.0;
  // The anchors' prior (the hidden segment's last pose carried by its joint centres): its sigma
  // grows from the floor by this much per second since the marker was seen.
  double anchor_prior_sigma_floor_mm = 15.0;
  double anchor_prior_sigma_growth_mm_per_s = 16.0;
  MarkerFilter::Options filter;
  // The constant-velocity baseline's white-acceleration spectral density (mm^2/s^3).
  double cv_acceleration_psd = 1.0e7;

  bool IsValid(std::string* why) const;
};

struct PredictorCounters {
  std::int64_t frames = 0;
  std::int64_t invalid_samples = 0;  // flagged measured but NaN, infinite or absurd
  std::int64_t rejected_frames = 0;  // wrong marker count; nothing fused
  std::int64_t bad_frame_times = 0;  // time did not advance; nominal interval used
  std::int64_t gated = 0;            // measurement parts rejected by the gate
  std::int64_t reinitialised = 0;    // filters restarted after repeated gating
  std::int64_t filter_resets = 0;    // filters that reset a broken covariance
};

// A point at a known distance from a marker this frame: the centre of a joint between the
// marker's segment, wholly hidden, and a neighbour still tracked (DESIGN 3.1 item 5). The centre
// is fixed in the hidden segment, so its distance to each of the segment's markers is constant.
// With it may come a prior for the marker: where the hidden segment's last pose, carried along by
// its joint centres, puts the marker now. It replaces the nearest tracked segment's rigid motion
// as the marker's position prior (same sigma).
struct JointAnchor {
  int marker = -1;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // the centre this frame, mm
  double distance_mm = 0.0;
  bool has_prior = false;
  Eigen::Vector3d prior_W = Eigen::Vector3d::Zero();
};

class MarkerPredictor {
 public:
  virtual ~MarkerPredictor() = default;
  [[nodiscard]] virtual const char* name() const = 0;
  // `out` must have one entry per marker of the set.
  virtual void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) = 0;
  // Anchors for the next Step only (the span must stay valid until then); the baselines ignore
  // them. Sorted by marker.
  void SetAnchors(std::span<const JointAnchor> anchors) { anchors_ = anchors; }
  // Forgets one marker (or all): it re-initialises from its next measurement.
  virtual void ResetMarker(int marker) = 0;
  void Reset();
  // A marker-set replacement between frames: takes each marker's state (filter, distance
  // statistics to markers also taken, time since measured) from `from`, a predictor of the same
  // kind, where old_of_new[m] >= 0 names marker m's index there. Allocation is allowed.
  virtual void TakeMarkerStates(const MarkerPredictor& from, std::span<const int> old_of_new) = 0;
  [[nodiscard]] virtual int marker_count() const = 0;
  [[nodiscard]] const PredictorCounters& counters() const { return counters_; }

 protected:
  PredictorCounters counters_;
  std::span<const JointAnchor> anchors_;
};

// The names MakePredictor accepts, the solver's first.
std::span<const std::string_view> PredictorNames();

// Throws std::invalid_argument on an unknown name or invalid options.
std::unique_ptr<MarkerPredictor> MakePredictor(std::string_view name, const MarkerSet& markers,
                                               const PredictorOptions& options = {});

}  // namespace skel::predict
