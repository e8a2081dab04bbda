// The per-frame solver: what the daemon runs on its real-time thread and `skel solve` runs over
// a file, frame by frame, with no look-ahead: it predicts missing markers (DESIGN 3.1), poses the
// segments (3.2) and estimates the joint centres (3.3), each part initialising on its own (3.6);
// the joint centres of hidden segments feed back into the prediction (3.1 item 5).
//
// Real-time contract: the constructor allocates everything; Step() allocates nothing, takes no
// lock, never logs and never throws.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/io/c3d.h"
#include "core/markerset/markerset.h"
#include "core/predict/predictor.h"
#include "core/solver/skeleton.h"

namespace skel {

struct SolverOptions {
  std::string predictor = "ukf";  // see predict::PredictorNames()
  predict::PredictorOptions prediction;
  // Segment poses and joint centres; false: marker prediction only (benchmarks, baselines).
  bool solve_skeleton = true;
  SkeletonOptions skeleton;
  // Joint centres as anchors of wholly hidden segments (the UKF only; the baselines ignore them).
  bool joint_anchors = true;
};

struct SolvedFrame {
  std::int64_t frame = 0;
  double time_s = 0.0;
  std::vector<MarkerEstimate> markers;      // the marker set's order
  std::vector<pose::SegmentPose> segments;  // MarkerSet::segments() order
  std::vector<JointEstimate> joints;        // MarkerSet::joints() order
};

class Solver {
 public:
  // Throws std::invalid_argument on bad options.
  Solver(const MarkerSet& markers, const SolverOptions& options);

  const SolvedFrame& Step(const MarkerFrame& in);

  // Between frames (DESIGN 3.6). Reset clears everything; ResetSegment a segment's reference,
  // its markers' filters and its joints; ResetJoint one joint's estimate. Real-time safe.
  // Out-of-range indices are ignored.
  void Reset();
  void ResetSegment(int segment);
  void ResetJoint(int joint);
  // Replaces the marker set (a rigid-body assignment) between frames. Segments whose name and
  // markers are unchanged keep their state, as do joints between two such segments and the
  // filters of markers kept under the same key; the rest re-initialises. Allocates. Throws
  // std::invalid_argument (and changes nothing) if the options do not suit the new set.
  void ReplaceMarkerSet(const MarkerSet& markers);

  [[nodiscard]] const MarkerSet& markers() const { return markers_; }
  [[nodiscard]] const predict::MarkerPredictor& predictor() const { return *predictor_; }
  [[nodiscard]] const SkeletonTracker& skeleton() const { return skeleton_; }
  [[nodiscard]] const SolvedFrame& last() const { return out_; }
  [[nodiscard]] const SolverOptions& options() const { return options_; }

 private:
  SolverOptions options_;
  MarkerSet markers_;
  std::unique_ptr<predict::MarkerPredictor> predictor_;
  SkeletonTracker skeleton_;
  SolvedFrame out_;
};

// Fills `frame` (sized to the set's markers) with frame index f of a recording: each bound
// marker's point, measured unless missing; unbound markers are never measured.
void FillMarkerFrame(const io::PointRecording& recording, const MarkerBinding& binding, int f,
                     MarkerFrame& frame);

}  // namespace skel
