// What every predictor shares: input sanitising, frame intervals, the marker set's geometry
// (which markers share a segment, how far apart segments are in the tree), running statistics
// of inter-marker distances, and per-marker snapshots of the last frame in which each missing
// marker was measured. Internal to core/predict.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "core/frame.h"
#include "core/markerset/markerset.h"
#include "core/predict/marker_filter.h"
#include "core/predict/predictor.h"

namespace skel::predict::internal {

// Welford's running mean and variance of one distance.
struct RunningDistance {
  int count = 0;
  double mean = 0.0;
  double m2 = 0.0;
  void Add(double d) {
    ++count;
    const double delta = d - mean;
    mean += delta / count;
    m2 += delta * (d - mean);
  }
  [[nodiscard]] double variance() const { return count > 1 ? m2 / (count - 1) : 0.0; }
};

class MarkerContext {
 public:
  MarkerContext(const MarkerSet& markers, const PredictorOptions& options);

  [[nodiscard]] int size() const { return static_cast<int>(clean_.size()); }

  // Copies `in` into the sanitised frame (invalid samples become missing, counted) and works out
  // the interval since the last frame. Returns false, fusing nothing, if the frame has the wrong
  // number of markers (then every marker is unmeasured this frame).
  bool BeginFrame(const MarkerFrame& in, PredictorCounters& counters);
  // Learns distances from pairs measured together, and remembers this frame's estimates so that
  // a marker going missing next frame has a snapshot of where everything was.
  void EndFrame(std::span<const MarkerEstimate> out);
  void ForgetMarker(int marker);
  // Takes the per-marker state of `from` (see MarkerPredictor::TakeMarkerStates).
  void TakeFrom(const MarkerContext& from, std::span<const int> old_of_new);

  [[nodiscard]] const MarkerInput& input(int m) const {
    return clean_[static_cast<std::size_t>(m)];
  }
  [[nodiscard]] bool measured(int m) const { return clean_[static_cast<std::size_t>(m)].measured; }
  [[nodiscard]] double dt() const { return dt_; }
  [[nodiscard]] double seconds_since_measured(int m) const {
    return since_measured_[static_cast<std::size_t>(m)];
  }
  [[nodiscard]] bool has_snapshot(int m) const {
    return has_snapshot_[static_cast<std::size_t>(m)];
  }

  // Measured markers on the same segment(s) as m, this frame, the best segment's count.
  [[nodiscard]] int MeasuredNeighbours(int m) const;

  // Rigid transfer from 3+ measured neighbours on one of m's segments (Horn, weighted by the
  // pairs' rigidity), from m's snapshot. sigma: the fit's residual and the pairs' spread.
  bool RigidTransfer(int m, Eigen::Vector3d* p_WM, double* sigma_mm) const;
  // The baseline's partial fill: smallest rotation from 2 measured neighbours, translation
  // from 1.
  bool PartialRigidTransfer(int m, Eigen::Vector3d* p_WM) const;
  // Distance constraints to up to 2 measured neighbours whose distance to m is known.
  int AddDistanceConstraints(int m, Measurement* z) const;
  // The whole of m's segment(s) hidden: move with the nearest segment of the tree that has 3+
  // markers measured now and in m's snapshot.
  bool SkeletonTransfer(int m, Eigen::Vector3d* p_WM) const;

 private:
  struct Neighbour {
    int marker;
    int pair;  // index into distances_
  };
  bool TransferFrom(int m, std::span<const int> helpers, Eigen::Vector3d* p_WM, double* rms) const;
  [[nodiscard]] const Eigen::Vector3d& snapshot(int m, int k) const {
    return snapshot_[static_cast<std::size_t>(m) * clean_.size() + static_cast<std::size_t>(k)];
  }
  [[nodiscard]] bool snapshot_measured(int m, int k) const {
    return snapshot_measured_[static_cast<std::size_t>(m) * clean_.size() +
                              static_cast<std::size_t>(k)] != 0;
  }

  PredictorOptions options_;
  std::vector<MarkerInput> clean_;
  double dt_ = 0.0;
  double last_time_s_ = 0.0;
  bool have_time_ = false;

  // Per marker, per segment it is on: the other markers of that segment.
  std::vector<std::vector<std::vector<Neighbour>>> neighbours_;
  std::vector<RunningDistance> distances_;
  std::vector<std::pair<int, int>> pairs_;
  // Per marker: segments ordered by distance in the joint tree (excluding its own).
  std::vector<std::vector<std::vector<int>>> nearby_segments_markers_;

  // Last frame's estimates and which were measured.
  std::vector<Eigen::Vector3d> previous_;
  std::vector<char> previous_measured_;
  // Snapshot per marker: every marker's position in the last frame m was measured.
  std::vector<Eigen::Vector3d> snapshot_;
  std::vector<char> snapshot_measured_;
  std::vector<char> has_snapshot_;
  std::vector<double> since_measured_;
};

}  // namespace skel::predict::internal
