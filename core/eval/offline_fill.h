// Offline gap filling: the yardsticks of the evaluator.
//
// These fills see the future: to fill a gap they use samples after it, which no real-time method
// can. They are not competitors of the solver's causal prediction; they say how hard a gap is
// (a gap that a spline fills to 1 mm is an easy one) and bound what batch gap filling of a C3D
// file can reach.
//
// Both fill one gap of one point: the frames [start_frame, start_frame + length_frames). They
// never read the samples inside that range (whether or not they are marked missing, so they can
// be called on the original recording as well as on an occluded copy) and skip missing samples
// outside it.
//   - Linear: straight line in time between the last measured sample before the gap and the
//     first measured sample after it.
//   - Cubic spline: per axis, the natural cubic spline (second derivative zero at both end
//     knots) through up to `support` measured samples on each side of the gap, the nearest ones,
//     knots at their frame numbers (so non-uniform when samples are missing), evaluated at the
//     gap's frames. With one knot on each side it is the linear fill.
// At an edge (no measured sample after the gap, or none before) both hold the nearest measured
// value and say so in FillResult::status; with no measured sample at all they return zeros with
// status kNoData.
#pragma once

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "core/io/c3d.h"

namespace skel::eval {

enum class FillMethod { kLinear, kCubicSpline };

// "linear", "spline": method names for the evaluator's reports.
std::string_view ToString(FillMethod method);

enum class FillStatus {
  kInterpolated,  // measured samples on both sides were used
  kHeldLast,      // nothing measured after the gap: the last value before it is held
  kHeldNext,      // nothing measured before the gap: the first value after it is held
  kNoData,        // the point is never measured outside the gap: positions are zero
};

std::string_view ToString(FillStatus status);

struct FillResult {
  std::vector<Eigen::Vector3d> positions;  // mm, one per gap frame, in frame order
  FillStatus status = FillStatus::kNoData;
  int knots_before = 0;  // measured samples used before the gap (frames < start_frame)
  int knots_after = 0;   // measured samples used after the gap (frames >= end)
};

struct FillOptions {
  int support = 10;  // spline: measured samples used on each side of the gap, >= 1
};

// Throws std::invalid_argument when point is not a point of the recording, the gap is empty or
// leaves [0, frame_count), or support < 1.
FillResult FillLinear(const io::PointRecording& recording, int point, int start_frame,
                      int length_frames);
FillResult FillCubicSpline(const io::PointRecording& recording, int point, int start_frame,
                           int length_frames, const FillOptions& options = {});
FillResult FillOffline(FillMethod method, const io::PointRecording& recording, int point,
                       int start_frame, int length_frames, const FillOptions& options = {});

}  // namespace skel::eval
